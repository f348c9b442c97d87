// PullPath: ends where asked, and turns a swapped pair around instead of through each other.
#include <injective_param/errors.hpp>
#include <injective_param/pull_path.hpp>

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace injective_param;

TEST_CASE("PullPath starts at the start and ends at the targets", "[pull_path]") {
  const std::vector<Eigen::Vector2d> from{{0, 0}, {3, 0}, {1, 2}, {4, 3}, {-1, 4}};
  const std::vector<Eigen::Vector2d> to{{1, 1}, {2, -3}, {5, 2}, {0, 0}, {3, 3}};
  const PullPath path(from, to);
  for (std::size_t i = 0; i < from.size(); ++i) {
    CHECK((path.at(0)[i] - from[i]).norm() < 1e-9);
    CHECK((path.at(1)[i] - to[i]).norm() < 1e-9);
  }
  CHECK_THROWS_AS(PullPath(from, {{0, 0}}), InputError);
}

TEST_CASE("PullPath: many points turned and scaled as one follow the rigid motion, centroid on its line", "[pull_path]") {
  // 3000 points of a jittered grid, the targets a rotation by 1 radian and a scaling by 1.3 of
  // them: every triangle's map is that similarity, so at time t the points are the start turned
  // by t radians and scaled by 1 + 0.3 t, up to a translation that puts their centroid on the
  // straight line between the two centroids. (Many points: the system is solved sparse.)
  std::vector<Eigen::Vector2d> from, to;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 50; ++j) from.emplace_back(i + 0.3 * std::sin(7.0 * i + 3.0 * j), j + 0.3 * std::cos(5.0 * i * j));
  const Eigen::Matrix2d turn = Eigen::Rotation2Dd(1.0).toRotationMatrix();
  for (const Eigen::Vector2d& p : from) to.push_back(1.3 * turn * p + Eigen::Vector2d(4, -2));
  const PullPath path(from, to);
  auto centroid = [](const std::vector<Eigen::Vector2d>& points) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : points) c += p;
    return Eigen::Vector2d(c / static_cast<double>(points.size()));
  };
  const Eigen::Vector2d c0 = centroid(from), c1 = centroid(to);
  for (const double t : {0.0, 0.25, 0.5, 1.0}) {
    INFO("t = " << t);
    const std::vector<Eigen::Vector2d> x = path.at(t);
    REQUIRE(x.size() == from.size());
    const Eigen::Vector2d c = (1 - t) * c0 + t * c1;
    CHECK((centroid(x) - c).norm() < 1e-9);
    const Eigen::Matrix2d motion = (1 + 0.3 * t) * Eigen::Rotation2Dd(t).toRotationMatrix();
    double worst = 0;
    for (std::size_t i = 0; i < from.size(); ++i) worst = std::max(worst, (x[i] - c - motion * (from[i] - c0)).norm());
    CHECK(worst < 1e-8);
  }
}

TEST_CASE("PullPath turns a half-turned triangle around its centre, keeping its size", "[pull_path]") {
  // Straight lines would take a and b through each other at t = 1/2.
  const std::vector<Eigen::Vector2d> from{{-1, 0}, {1, 0}, {0, 1}};
  const std::vector<Eigen::Vector2d> to{{1, 0}, {-1, 0}, {0, -1}};
  const PullPath path(from, to);
  for (int step = 0; step <= 10; ++step) {
    const std::vector<Eigen::Vector2d> x = path.at(step / 10.0);
    CHECK((x[0] - x[1]).norm() == Approx(2.0).epsilon(1e-9));
    CHECK((x[0] - x[2]).norm() == Approx(std::sqrt(2.0)).epsilon(1e-9));
  }
}

TEST_CASE("PullPath: two points, points on a line or coinciding start points move on straight lines", "[pull_path]") {
  const PullPath pair({{0, 0}, {1, 0}}, {{2, 2}, {3, 4}});
  CHECK((pair.at(0.5)[1] - Eigen::Vector2d(2, 2)).norm() < 1e-12);
  const PullPath line({{0, 0}, {1, 0}, {2, 0}}, {{0, 1}, {1, 1}, {2, 1}});
  CHECK((line.at(0.25)[2] - Eigen::Vector2d(2, 0.25)).norm() < 1e-12);
  const PullPath twice({{0, 0}, {1, 0}, {0, 1}, {1, 0}}, {{0, 0}, {2, 0}, {0, 1}, {3, 0}});
  CHECK((twice.at(0.5)[3] - Eigen::Vector2d(2, 0)).norm() < 1e-12);
}

TEST_CASE("PullPath refuses points that are not finite, and times outside [0, 1]", "[pull_path]") {
  const std::vector<Eigen::Vector2d> from{{0, 0}, {1, 0}, {0, 1}}, to{{1, 1}, {0, 1}, {1, 0}};
  std::vector<Eigen::Vector2d> bad = to;
  bad[1].x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(PullPath(from, bad), Catch::Contains("point 1 is not finite"));
  bad[1].x() = 1e300;  // finite, but its squares overflow
  CHECK_THROWS_WITH(PullPath(from, bad), Catch::Contains("supported range"));
  const PullPath path(from, to);
  CHECK_THROWS_WITH(path.at(5), Catch::Contains("t must be in [0, 1]"));
  CHECK_THROWS_WITH(path.at(std::numeric_limits<double>::quiet_NaN()), Catch::Contains("t must be in [0, 1]"));
  CHECK(path.at(1)[0] == to[0]);
}
