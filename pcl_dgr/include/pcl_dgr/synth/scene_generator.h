#pragma once
/// @file Random indoor rooms: walls with doors, windows and niches, furniture built from
/// primitives (kitchen units, tables, chairs, shelves with books, beds, sofas, desks, ...), small
/// clutter on every support surface, wall decorations. Deterministic per (seed, scene index).

#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Parameters of the room generator. Sizes in metres.
struct SceneParams {
  Eigen::Vector3d min_size = Eigen::Vector3d(3.0, 3.0, 2.4); ///< smallest W, D, H
  Eigen::Vector3d max_size = Eigen::Vector3d(8.0, 8.0, 3.0); ///< largest W, D, H
  double ceiling_probability = 0.85;                         ///< rooms without a ceiling show nothing above the walls
  int min_doors = 1;
  int max_doors = 2;
  int min_windows = 0;
  int max_windows = 3;
  double niche_probability = 0.4;        ///< chance of each of up to two wall niches/alcoves
  double furniture_density = 1.0;        ///< scales the number of floor objects (about 0.4 per m^2)
  double clutter_density = 1.0;          ///< scales the small objects per m^2 of support surface (about 20)
  double dark_probability = 0.08;        ///< chance that an object is IR-dark (patchy depth)
  double axis_aligned_probability = 0.6; ///< free-standing objects parallel to the walls
  /// Relative weights of kitchen, office, living room, bedroom. Kitchens are favoured because
  /// the real validation scenes (3DMatch redkitchen) are kitchens.
  std::array<double, 4> room_type_weights = {{0.4, 0.2, 0.2, 0.2}};
};

/// @brief Makes random rooms. makeScene(i) depends only on (params, seed, i), so scenes can be
/// generated in any order or in parallel.
class SceneGenerator {
public:
  /// @brief A generator for the given parameters and seed.
  explicit SceneGenerator(const SceneParams& params = SceneParams(), std::uint64_t seed = 0);

  /// @brief The scene with the given index, with its BVH built.
  Scene makeScene(int index) const;

  /// @brief The parameters in use.
  const SceneParams& params() const { return params_; }

private:
  SceneParams params_;
  std::uint64_t seed_;
};

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
