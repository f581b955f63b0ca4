#pragma once
/// @file Analytic indoor scenes: primitives (boxes, cylinders, ellipsoids, planar quads with
/// holes), exact ray casting through a bounding volume hierarchy, and distance queries.
///
/// World frame: metres, z up, the room spans [0, W] x [0, D] x [0, H] with the floor at z = 0.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Shape of a primitive, defined in its local frame.
enum class Shape : std::uint8_t {
  Box,       ///< |x| <= hx, |y| <= hy, |z| <= hz
  Cylinder,  ///< x^2 + y^2 <= r^2 (r = half_size.x), |z| <= half_size.z, closed by caps
  Ellipsoid, ///< (x/rx)^2 + (y/ry)^2 + (z/rz)^2 <= 1
  Quad       ///< z = 0, |x| <= hx, |y| <= hy, minus rectangular holes (walls with openings)
};

/// @brief How the virtual depth sensor sees a surface.
enum class Material : std::uint8_t {
  Diffuse,   ///< normal returns
  Dark,      ///< IR-absorbing (black plastic, dark fabric): patchy missing depth
  Absorbing, ///< no return at all (screens, glossy black surfaces)
  Foliage    ///< leaves and hedges: a LiDAR beam often passes on (lidar.h); the depth camera sees it as Diffuse
};

/// @brief Axis-aligned rectangle in a quad's local (x, y) coordinates: a hole (door, window).
struct Rect2 {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

/// @brief One analytic primitive. Solids (box, cylinder, ellipsoid) are closed; quads are thin.
struct Primitive {
  Shape shape = Shape::Box;
  Material material = Material::Diffuse;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity(); ///< local -> world
  Eigen::Vector3d half_size = Eigen::Vector3d::Constant(0.5);
  std::vector<Rect2> holes; ///< Quad only
  int object_id = -1;       ///< the furniture object it belongs to (-1: room shell)

  /// @brief World-space bounding box.
  Eigen::AlignedBox3d bounds() const;
  /// @brief Unsigned distance from p (world) to the primitive's surface (exact for boxes,
  /// cylinders and quads without holes; a close approximation for ellipsoids and near holes).
  double surfaceDistance(const Eigen::Vector3d& p) const;
};

/// @brief Result of a ray cast.
struct RayHit {
  float t = 0;                                      ///< ray parameter of the hit
  int primitive = -1;                               ///< index into Scene::primitives
  Eigen::Vector3f normal = Eigen::Vector3f::Zero(); ///< unit world normal, facing the ray
};

/// @brief Kind of room; decides which furniture the generator places.
enum class RoomType : std::uint8_t { Kitchen, Office, Living, Bedroom };

/// @brief Human-readable room type.
std::string roomTypeName(RoomType type);

/// @brief A static scene of primitives with a ray-casting acceleration structure.
///
/// Fill `primitives`, then call build() once before casting rays (SceneGenerator does this).
/// Casting is thread-safe (const); the result of a cast does not depend on the BVH layout
/// because equal-distance hits are broken by the lower primitive index.
class Scene {
public:
  std::vector<Primitive> primitives;
  Eigen::Vector3d room_size = Eigen::Vector3d(4, 4, 2.6); ///< W, D, H of the main room
  RoomType room_type = RoomType::Living;
  int num_objects = 0; ///< furniture objects (object ids 0 .. num_objects-1)
  int index = 0;       ///< the scene's index in its generator
  /// Quads with a half size above this that intersect [0, room_size] are tested by every ray
  /// instead of entering the BVH (room shells); streets raise it so that only the ground is.
  double global_quad_half_size = 1.0;

  /// @brief Builds the BVH over `primitives` (call again after changing them).
  void build();

  /// @brief Nearest hit of the ray o + t d with t in (t_min, t_max). `d` need not be unit
  /// length (the sensor uses d with d_z = 1 in camera coordinates so that t is the depth).
  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min, float t_max, RayHit& hit) const;

  /// @brief True when anything lies on the ray for t in (t_min, t_max) (shadow rays).
  bool occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_min, float t_max) const;

  /// @brief Unsigned distance from p to the nearest surface (brute force over primitives).
  double surfaceDistance(const Eigen::Vector3d& p) const;

  /// @brief Distance from p to the nearest primitive bounding box (0 inside one); the camera
  /// path keeps this above a margin so that it never enters furniture.
  double clearance(const Eigen::Vector3d& p) const;

  /// @brief True when p is inside the main room, at least `margin` from walls, floor, ceiling
  /// and from the bounding box of every other primitive.
  bool isFree(const Eigen::Vector3d& p, double margin) const;

  /// @brief Whether build() has been called since the last change of the primitive count.
  bool built() const { return !nodes_.empty() && built_count_ == primitives.size(); }

private:
  struct Node {
    float bmin[3];
    float bmax[3];
    std::int32_t right_or_first; ///< inner: index of the right child; leaf: first entry in order_
    std::int16_t count;          ///< 0 for inner nodes
    std::int16_t axis;
  };
  struct PrimData {
    float bmin[3]; ///< world bounding box, tested before the exact intersection
    float bmax[3];
    float c[3];
    float r[9]; ///< world -> local rotation, row-major (R^T)
    float h[3];
    std::uint8_t shape;
    std::int32_t hole_begin;
    std::int32_t hole_count;
  };

  int buildNode(std::vector<int>& idx, int begin, int end, const std::vector<Eigen::AlignedBox3f>& boxes,
                std::vector<Eigen::Vector3f>& centroids);
  bool intersectPrim(int p, const float o[3], const float d[3], float t_min, float& t, float n_world[3]) const;

  std::vector<Node> nodes_;
  std::vector<int> order_;
  std::vector<int> global_; ///< large quads (floor, walls, ceiling), tested for every ray
  std::vector<PrimData> data_;
  std::vector<float> holes_; ///< x0, y0, x1, y1 per hole
  std::size_t built_count_ = 0;
};

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
