// The dominant plane kept out of feature matching (the ground of a LiDAR scan).
#include "test_support.h"

#include <pcl_dgr/frontend/dominant_plane.h>

#include <Eigen/Geometry>

#include <limits>
#include <random>

using namespace pcl_dgr::frontend;

namespace {

// A tilted ground of 3000 points (+-2 cm) and 600 points of a box standing on it, in a frame
// that is not the ground's: the plane must be found from the points, not from an axis.
std::vector<Eigen::Vector3f> groundAndBox(std::vector<char>* is_ground, std::uint32_t seed = 3)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f), noise(-0.02f, 0.02f), side(0.0f, 2.0f);
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(0.7f, Eigen::Vector3f(1, 2, 3).normalized()) *
                             Eigen::AngleAxisf(0.05f, Eigen::Vector3f::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3f t(4.0f, -2.0f, 7.0f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 3000; ++i) {
    points.push_back(R * Eigen::Vector3f(u(rng), u(rng), noise(rng)) + t);
    is_ground->push_back(1);
  }
  for (int i = 0; i < 600; ++i) { // the faces of a 2 m box from 0.5 m above the ground up
    Eigen::Vector3f p(side(rng), side(rng), 0.5f + side(rng));
    p[i % 3] = (i / 3) % 2 ? 2.0f : 0.0f;
    if (i % 3 == 2)
      p.z() += 0.5f;
    points.push_back(R * p + t);
    is_ground->push_back(0);
  }
  return points;
}

} // namespace

TEST_CASE("the dominant plane is found in any frame and holds the ground's points only", "[frontend]")
{
  std::vector<char> truth;
  const std::vector<Eigen::Vector3f> points = groundAndBox(&truth);
  const PlaneFit fit = fitDominantPlane(points, 0.1);
  REQUIRE(fit.on_plane.size() == points.size());
  std::size_t ground_found = 0, box_taken = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ground_found += truth[i] && fit.on_plane[i];
    box_taken += !truth[i] && fit.on_plane[i];
  }
  CHECK(ground_found == 3000);
  CHECK(box_taken == 0);
  CHECK(fit.inliers == 3000);
  CHECK(fit.coefficients.head<3>().norm() == Approx(1.0f).epsilon(1e-4));
  // Same points, same plane: RANSAC is seeded with PCL's constant.
  CHECK(fitDominantPlane(points, 0.1).on_plane == fit.on_plane);
  CHECK_THROWS_AS(fitDominantPlane(points, 0.0), std::invalid_argument);
}

TEST_CASE("excluding the dominant plane clears only valid ground points, and never all of a cloud", "[frontend]")
{
  std::vector<char> truth;
  std::vector<Eigen::Vector3f> points = groundAndBox(&truth);
  points.push_back(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  truth.push_back(0);
  std::vector<char> valid(points.size(), 1);
  valid[0] = 0;                 // a ground point without a descriptor stays without one
  valid[points.size() - 2] = 0; // a box point too
  const std::vector<char> before = valid;
  CHECK(excludeDominantPlane(points, 0.1, valid) == 2999);
  for (std::size_t i = 0; i < points.size(); ++i)
    CHECK(valid[i] == (truth[i] ? 0 : before[i]));

  // A cloud that is only its plane keeps its matches: there is nothing else to match.
  std::vector<Eigen::Vector3f> ground(points.begin(), points.begin() + 3000);
  std::vector<char> all(ground.size(), 1);
  CHECK(excludeDominantPlane(ground, 0.1, all) == 0);
  CHECK(std::count(all.begin(), all.end(), 1) == 3000);

  std::vector<char> wrong_size(3, 1);
  CHECK_THROWS_AS(excludeDominantPlane(points, 0.1, wrong_size), std::invalid_argument);
  std::vector<Eigen::Vector3f> two = {Eigen::Vector3f::Zero(), Eigen::Vector3f::Ones()};
  std::vector<char> two_valid(2, 1);
  CHECK(excludeDominantPlane(two, 0.1, two_valid) == 0); // too few points for a plane
}
