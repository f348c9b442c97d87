// injective_param/errors.hpp — the exception raised for bad input.
//
// Every check of user-supplied data (files, matrices, constraints) throws InputError with a
// message naming the problem and where it is (file, line, vertex or face index). Failure of the
// algorithm on valid input is never an exception: it is reported in the returned result.
#pragma once

#include <charconv>
#include <stdexcept>
#include <string>

namespace injective_param {

struct InputError : std::runtime_error {
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// An option check: unless `ok`, InputError "NAME RULE, got VALUE" ("Options::sd.scaffold_weight
// must be finite and >= 0, got -1e-07"): the option is named as the caller wrote it, and a number
// is shown in its shortest exact form (1.0000001, not the 1 that six digits would print).
template <class T>
void require_option(bool ok, const std::string& name, const char* rule, const T& value) {
  if (ok) return;
  char text[64];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  throw InputError(name + " " + rule + ", got " + std::string(text, end));
}

}  // namespace injective_param
