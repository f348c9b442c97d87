// injective_param/detail/quiet_openmesh.hpp — internal: OpenMesh's error stream off for a scope.
//
// OpenMesh prints "PolyMeshT::add_face: complex edge" to stderr for each face it refuses; the
// library throws a message naming the face instead, so the print is only noise for the user.
#pragma once

#include <OpenMesh/Core/System/omstream.hh>

namespace injective_param::detail {

struct QuietOpenMesh {
  bool was_enabled = omerr().is_enabled();
  QuietOpenMesh() { omerr().disable(); }
  ~QuietOpenMesh() {
    if (was_enabled) omerr().enable();
  }
  QuietOpenMesh(const QuietOpenMesh&) = delete;
  QuietOpenMesh& operator=(const QuietOpenMesh&) = delete;
};

}  // namespace injective_param::detail
