// Ray casting and distance queries for analytic scenes.
//
// Rays are cast in single precision: scenes are at most ~10 m across, so float resolves
// micrometres, and float halves the memory traffic of the BVH. Distances for tests and camera
// placement use double precision.
#include <pcl_dgr/synth/scene.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

std::string roomTypeName(RoomType type)
{
  switch (type) {
  case RoomType::Kitchen: return "kitchen";
  case RoomType::Office: return "office";
  case RoomType::Living: return "living";
  case RoomType::Bedroom: return "bedroom";
  }
  return "unknown";
}

Eigen::AlignedBox3d Primitive::bounds() const
{
  Eigen::Vector3d h = half_size;
  if (shape == Shape::Cylinder)
    h = Eigen::Vector3d(half_size.x(), half_size.x(), half_size.z());
  else if (shape == Shape::Quad)
    h.z() = 0;
  // Extent of a rotated box: |R| * h.
  const Eigen::Vector3d e = rotation.cwiseAbs() * h;
  return Eigen::AlignedBox3d(center - e, center + e);
}

namespace {

// Distance from a 2D point to the solid rectangle [x0,x1]x[y0,y1] (0 inside).
double rectDistance(double x, double y, double x0, double y0, double x1, double y1)
{
  const double dx = std::max({x0 - x, 0.0, x - x1});
  const double dy = std::max({y0 - y, 0.0, y - y1});
  return std::hypot(dx, dy);
}

} // namespace

double Primitive::surfaceDistance(const Eigen::Vector3d& p) const
{
  const Eigen::Vector3d q = rotation.transpose() * (p - center);
  switch (shape) {
  case Shape::Box: {
    const Eigen::Vector3d d = q.cwiseAbs() - half_size;
    const double outside = d.cwiseMax(0.0).norm();
    const double inside = std::min(d.maxCoeff(), 0.0);
    return std::abs(outside + inside);
  }
  case Shape::Cylinder: {
    const double r = half_size.x();
    const Eigen::Vector2d d(std::hypot(q.x(), q.y()) - r, std::abs(q.z()) - half_size.z());
    const double outside = d.cwiseMax(0.0).norm();
    const double inside = std::min(d.maxCoeff(), 0.0);
    return std::abs(outside + inside);
  }
  case Shape::Ellipsoid: {
    // Bound of Quilez: exact for spheres, within a few percent for moderate aspect ratios.
    const double k0 = q.cwiseQuotient(half_size).norm();
    const double k1 = q.cwiseQuotient(half_size.cwiseProduct(half_size)).norm();
    if (k1 < 1e-12)
      return half_size.minCoeff();
    return std::abs(k0 * (k0 - 1.0) / k1);
  }
  case Shape::Quad: {
    const double hx = half_size.x(), hy = half_size.y();
    double in_plane = rectDistance(q.x(), q.y(), -hx, -hy, hx, hy);
    if (in_plane == 0.0) {
      for (const Rect2& h : holes) {
        if (q.x() > h.x0 && q.x() < h.x1 && q.y() > h.y0 && q.y() < h.y1) {
          // Inside the opening: the nearest solid part is across the nearest edge that is not
          // on the quad's border (a door's bottom edge lies on the floor line).
          double e = std::numeric_limits<double>::infinity();
          if (h.x0 > -hx + 1e-9)
            e = std::min(e, q.x() - h.x0);
          if (h.x1 < hx - 1e-9)
            e = std::min(e, h.x1 - q.x());
          if (h.y0 > -hy + 1e-9)
            e = std::min(e, q.y() - h.y0);
          if (h.y1 < hy - 1e-9)
            e = std::min(e, h.y1 - q.y());
          in_plane = std::isfinite(e) ? e : 1e3;
          break;
        }
      }
    }
    return std::hypot(in_plane, q.z());
  }
  }
  return std::numeric_limits<double>::infinity();
}

// ---------------------------------------------------------------------------------------------
// BVH

int Scene::buildNode(std::vector<int>& idx, int begin, int end, const std::vector<Eigen::AlignedBox3f>& boxes,
                     std::vector<Eigen::Vector3f>& centroids)
{
  const int node_index = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::AlignedBox3f box;
  Eigen::AlignedBox3f cbox;
  for (int i = begin; i < end; ++i) {
    box.extend(boxes[idx[i]]);
    cbox.extend(centroids[idx[i]]);
  }
  {
    Node& n = nodes_[node_index];
    for (int a = 0; a < 3; ++a) {
      n.bmin[a] = box.min()[a];
      n.bmax[a] = box.max()[a];
    }
  }
  const int count = end - begin;
  auto area = [](const Eigen::AlignedBox3f& b) {
    if (b.isEmpty())
      return 0.0f;
    const Eigen::Vector3f e = b.sizes();
    return 2.0f * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
  };
  // Binned surface-area heuristic: the split that minimises the expected number of primitive
  // tests; a leaf when no split is cheaper than testing everything.
  constexpr int kBins = 16;
  int best_axis = -1, best_split = 0;
  float best_cost = static_cast<float>(count); // cost of a leaf, relative to one primitive test
  const float parent_area = std::max(area(box), 1e-12f);
  if (count > 2) {
    for (int axis = 0; axis < 3; ++axis) {
      const float lo = cbox.min()[axis], ext = cbox.max()[axis] - lo;
      if (ext <= 1e-9f)
        continue;
      Eigen::AlignedBox3f bin_box[kBins];
      int bin_count[kBins] = {0};
      for (int i = begin; i < end; ++i) {
        const int b = std::min(kBins - 1, static_cast<int>(kBins * (centroids[idx[i]][axis] - lo) / ext));
        bin_box[b].extend(boxes[idx[i]]);
        ++bin_count[b];
      }
      float right_area[kBins];
      int right_count[kBins];
      Eigen::AlignedBox3f acc;
      int c = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.extend(bin_box[b]);
        c += bin_count[b];
        right_area[b] = area(acc);
        right_count[b] = c;
      }
      acc.setEmpty();
      c = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        acc.extend(bin_box[b]);
        c += bin_count[b];
        if (c == 0 || right_count[b + 1] == 0)
          continue;
        const float cost = 0.3f + (area(acc) * c + right_area[b + 1] * right_count[b + 1]) / parent_area;
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = axis;
          best_split = b;
        }
      }
    }
  }
  if (best_axis < 0 && count > 8) {
    // Degenerate centroids: fall back to a median split so that leaves stay small.
    best_axis = 0;
    const Eigen::Vector3f ext = cbox.sizes();
    if (ext.y() > ext[best_axis])
      best_axis = 1;
    if (ext.z() > ext[best_axis])
      best_axis = 2;
    best_split = -1;
  }
  if (best_axis < 0) {
    Node& n = nodes_[node_index];
    n.right_or_first = static_cast<std::int32_t>(order_.size());
    n.count = static_cast<std::int16_t>(count);
    n.axis = 0;
    for (int i = begin; i < end; ++i)
      order_.push_back(idx[i]);
    return node_index;
  }
  int mid;
  const int axis = best_axis;
  if (best_split >= 0) {
    const float lo = cbox.min()[axis], ext = cbox.max()[axis] - lo;
    // Partition by bin; ties resolved by index so that the tree never depends on the library.
    std::sort(idx.begin() + begin, idx.begin() + end, [&](int a, int b) {
      const float ca = centroids[a][axis], cb = centroids[b][axis];
      return ca < cb || (ca == cb && a < b);
    });
    mid = begin;
    while (mid < end &&
           std::min(kBins - 1, static_cast<int>(kBins * (centroids[idx[mid]][axis] - lo) / ext)) <= best_split)
      ++mid;
    if (mid == begin || mid == end)
      mid = begin + count / 2;
  } else {
    mid = begin + count / 2;
    std::nth_element(idx.begin() + begin, idx.begin() + mid, idx.begin() + end, [&](int a, int b) {
      const float ca = centroids[a][axis], cb = centroids[b][axis];
      return ca < cb || (ca == cb && a < b);
    });
  }
  buildNode(idx, begin, mid, boxes, centroids); // left child is node_index + 1
  const int right = buildNode(idx, mid, end, boxes, centroids);
  Node& n = nodes_[node_index];
  n.right_or_first = right;
  n.count = 0;
  n.axis = static_cast<std::int16_t>(axis);
  return node_index;
}

void Scene::build()
{
  nodes_.clear();
  order_.clear();
  data_.clear();
  holes_.clear();
  const int n = static_cast<int>(primitives.size());
  if (n == 0)
    throw std::invalid_argument("Scene::build: no primitives");
  std::vector<Eigen::AlignedBox3f> boxes(n);
  std::vector<Eigen::Vector3f> centroids(n);
  data_.resize(n);
  for (int i = 0; i < n; ++i) {
    const Primitive& p = primitives[i];
    const Eigen::AlignedBox3d b = p.bounds();
    // Pad by a hair so that flat quads still have a non-empty slab.
    boxes[i] = Eigen::AlignedBox3f(b.min().cast<float>() - Eigen::Vector3f::Constant(1e-4f),
                                   b.max().cast<float>() + Eigen::Vector3f::Constant(1e-4f));
    centroids[i] = boxes[i].center();
    PrimData& d = data_[i];
    const Eigen::Matrix3d rt = p.rotation.transpose();
    for (int a = 0; a < 3; ++a) {
      d.bmin[a] = boxes[i].min()[a];
      d.bmax[a] = boxes[i].max()[a];
      d.c[a] = static_cast<float>(p.center[a]);
      d.h[a] = static_cast<float>(p.half_size[a]);
      for (int b2 = 0; b2 < 3; ++b2)
        d.r[a * 3 + b2] = static_cast<float>(rt(a, b2));
    }
    d.shape = static_cast<std::uint8_t>(p.shape);
    d.hole_begin = static_cast<std::int32_t>(holes_.size() / 4);
    d.hole_count = static_cast<std::int32_t>(p.shape == Shape::Quad ? p.holes.size() : 0);
    if (p.shape == Shape::Quad)
      for (const Rect2& h : p.holes) {
        holes_.push_back(static_cast<float>(h.x0));
        holes_.push_back(static_cast<float>(h.y0));
        holes_.push_back(static_cast<float>(h.x1));
        holes_.push_back(static_cast<float>(h.y1));
      }
  }
  // Room-sized quads overlap every other bounding box and would make the BVH useless; they are
  // few, so every ray tests them directly.
  global_.clear();
  std::vector<int> idx;
  const Eigen::AlignedBox3d room(Eigen::Vector3d::Constant(-0.02), room_size + Eigen::Vector3d::Constant(0.02));
  for (int i = 0; i < n; ++i) {
    const Primitive& p = primitives[i];
    if (p.shape == Shape::Quad && p.half_size.head<2>().maxCoeff() > global_quad_half_size &&
        room.intersects(p.bounds()))
      global_.push_back(i);
    else
      idx.push_back(i);
  }
  if (idx.empty()) { // keep a valid (one-leaf) tree
    idx.push_back(global_.back());
    global_.pop_back();
  }
  nodes_.reserve(2 * idx.size());
  buildNode(idx, 0, static_cast<int>(idx.size()), boxes, centroids);
  built_count_ = primitives.size();
}

namespace {

inline bool slab(const float bmin[3], const float bmax[3], const float o[3], const float inv[3], float t_min,
                 float t_max, float& t_entry)
{
  float t0 = t_min, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    float ta = (bmin[a] - o[a]) * inv[a];
    float tb = (bmax[a] - o[a]) * inv[a];
    if (ta > tb)
      std::swap(ta, tb);
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
    if (t0 > t1)
      return false;
  }
  t_entry = t0;
  return true;
}

} // namespace

bool Scene::intersectPrim(int p, const float o[3], const float d[3], float t_min, float& t, float n_world[3]) const
{
  const PrimData& pd = data_[p];
  const float rel[3] = {o[0] - pd.c[0], o[1] - pd.c[1], o[2] - pd.c[2]};
  float ol[3], dl[3];
  for (int a = 0; a < 3; ++a) {
    ol[a] = pd.r[a * 3] * rel[0] + pd.r[a * 3 + 1] * rel[1] + pd.r[a * 3 + 2] * rel[2];
    dl[a] = pd.r[a * 3] * d[0] + pd.r[a * 3 + 1] * d[1] + pd.r[a * 3 + 2] * d[2];
  }
  float nl[3] = {0, 0, 0};
  float th = 0;
  const float* h = pd.h;
  switch (static_cast<Shape>(pd.shape)) {
  case Shape::Box: {
    float tn = -std::numeric_limits<float>::infinity();
    float tf = std::numeric_limits<float>::infinity();
    int axis = -1;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(dl[a]) < 1e-20f) {
        if (std::abs(ol[a]) > h[a])
          return false;
        continue;
      }
      const float inv = 1.0f / dl[a];
      float t1 = (-h[a] - ol[a]) * inv;
      float t2 = (h[a] - ol[a]) * inv;
      if (t1 > t2)
        std::swap(t1, t2);
      if (t1 > tn) {
        tn = t1;
        axis = a;
      }
      tf = std::min(tf, t2);
    }
    if (axis < 0 || tn > tf || tn <= t_min || tn > t)
      return false;
    th = tn;
    nl[axis] = dl[axis] > 0 ? -1.0f : 1.0f;
    break;
  }
  case Shape::Cylinder: {
    const float r = h[0], hz = h[2];
    bool found = false;
    float best = t;
    const float a = dl[0] * dl[0] + dl[1] * dl[1];
    if (a > 1e-20f) {
      const float b = ol[0] * dl[0] + ol[1] * dl[1];
      const float c = ol[0] * ol[0] + ol[1] * ol[1] - r * r;
      const float disc = b * b - a * c;
      if (disc >= 0) {
        const float t0 = (-b - std::sqrt(disc)) / a;
        if (t0 > t_min && t0 <= best && std::abs(ol[2] + t0 * dl[2]) <= hz) {
          best = t0;
          nl[0] = (ol[0] + t0 * dl[0]) / r;
          nl[1] = (ol[1] + t0 * dl[1]) / r;
          nl[2] = 0;
          found = true;
        }
      }
    }
    if (std::abs(dl[2]) > 1e-20f) {
      for (int s = -1; s <= 1; s += 2) {
        const float tc = (s * hz - ol[2]) / dl[2];
        if (tc > t_min && tc <= best) {
          const float x = ol[0] + tc * dl[0], y = ol[1] + tc * dl[1];
          if (x * x + y * y <= r * r) {
            best = tc;
            nl[0] = 0;
            nl[1] = 0;
            nl[2] = static_cast<float>(s);
            found = true;
          }
        }
      }
    }
    if (!found)
      return false;
    th = best;
    break;
  }
  case Shape::Ellipsoid: {
    const float os[3] = {ol[0] / h[0], ol[1] / h[1], ol[2] / h[2]};
    const float ds[3] = {dl[0] / h[0], dl[1] / h[1], dl[2] / h[2]};
    const float a = ds[0] * ds[0] + ds[1] * ds[1] + ds[2] * ds[2];
    const float b = os[0] * ds[0] + os[1] * ds[1] + os[2] * ds[2];
    const float c = os[0] * os[0] + os[1] * os[1] + os[2] * os[2] - 1.0f;
    const float disc = b * b - a * c;
    if (disc < 0)
      return false;
    const float t0 = (-b - std::sqrt(disc)) / a;
    if (t0 <= t_min || t0 > t)
      return false;
    th = t0;
    for (int k = 0; k < 3; ++k)
      nl[k] = (ol[k] + t0 * dl[k]) / (h[k] * h[k]);
    break;
  }
  case Shape::Quad: {
    if (std::abs(dl[2]) < 1e-20f)
      return false;
    const float tq = -ol[2] / dl[2];
    if (tq <= t_min || tq > t)
      return false;
    const float x = ol[0] + tq * dl[0], y = ol[1] + tq * dl[1];
    if (std::abs(x) > h[0] || std::abs(y) > h[1])
      return false;
    const float* hp = holes_.data() + 4 * pd.hole_begin;
    for (int k = 0; k < pd.hole_count; ++k, hp += 4)
      if (x > hp[0] && x < hp[2] && y > hp[1] && y < hp[3])
        return false;
    th = tq;
    nl[2] = dl[2] > 0 ? -1.0f : 1.0f;
    break;
  }
  }
  // World normal = R * n_local; R's columns are the rows of the stored R^T.
  float len2 = 0;
  for (int a = 0; a < 3; ++a) {
    n_world[a] = pd.r[a] * nl[0] + pd.r[3 + a] * nl[1] + pd.r[6 + a] * nl[2];
    len2 += n_world[a] * n_world[a];
  }
  const float inv_len = len2 > 0 ? 1.0f / std::sqrt(len2) : 0.0f;
  for (int a = 0; a < 3; ++a)
    n_world[a] *= inv_len;
  t = th;
  return true;
}

bool Scene::intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min, float t_max,
                      RayHit& hit) const
{
  if (!built())
    throw std::logic_error("Scene::intersect: call build() first");
  const float o[3] = {origin.x(), origin.y(), origin.z()};
  const float d[3] = {dir.x(), dir.y(), dir.z()};
  float inv[3];
  for (int a = 0; a < 3; ++a)
    inv[a] = 1.0f / (std::abs(d[a]) > 1e-30f ? d[a] : (d[a] < 0 ? -1e-30f : 1e-30f));
  float best = t_max;
  int best_prim = -1;
  float best_n[3] = {0, 0, 0};
  struct Entry {
    int node;
    float t;
  } stack[64];
  int sp = 0;
  int ni = 0;
  for (int p : global_) {
    float t = best;
    float nw[3];
    if (intersectPrim(p, o, d, t_min, t, nw) && (t < best || best_prim < 0 || p < best_prim)) {
      best = t;
      best_prim = p;
      best_n[0] = nw[0];
      best_n[1] = nw[1];
      best_n[2] = nw[2];
    }
  }
  float t_root;
  const bool enter = slab(nodes_[0].bmin, nodes_[0].bmax, o, inv, t_min, best, t_root);
  while (enter) {
    const Node& n = nodes_[ni];
    if (n.count > 0) {
      for (int k = 0; k < n.count; ++k) {
        const int p = order_[n.right_or_first + k];
        float t = best;
        float nw[3];
        float te;
        if (!slab(data_[p].bmin, data_[p].bmax, o, inv, t_min, best, te))
          continue;
        if (intersectPrim(p, o, d, t_min, t, nw) && (t < best || best_prim < 0 || p < best_prim)) {
          best = t;
          best_prim = p;
          best_n[0] = nw[0];
          best_n[1] = nw[1];
          best_n[2] = nw[2];
        }
      }
    } else {
      const int l = ni + 1, r = n.right_or_first;
      float tl = 0, tr = 0;
      const bool hl = slab(nodes_[l].bmin, nodes_[l].bmax, o, inv, t_min, best, tl);
      const bool hr = slab(nodes_[r].bmin, nodes_[r].bmax, o, inv, t_min, best, tr);
      if (hl && hr) {
        if (tl <= tr) {
          stack[sp++] = {r, tr};
          ni = l;
        } else {
          stack[sp++] = {l, tl};
          ni = r;
        }
        continue;
      }
      if (hl) {
        ni = l;
        continue;
      }
      if (hr) {
        ni = r;
        continue;
      }
    }
    // Pop the next node that can still hold a nearer (or equally near) hit.
    bool found = false;
    while (sp > 0) {
      const Entry e = stack[--sp];
      if (e.t <= best) {
        ni = e.node;
        found = true;
        break;
      }
    }
    if (!found)
      break;
  }
  if (best_prim < 0)
    return false;
  hit.t = best;
  hit.primitive = best_prim;
  hit.normal = Eigen::Vector3f(best_n[0], best_n[1], best_n[2]);
  return true;
}

bool Scene::occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min, float t_max) const
{
  if (!built())
    throw std::logic_error("Scene::occluded: call build() first");
  const float o[3] = {origin.x(), origin.y(), origin.z()};
  const float d[3] = {dir.x(), dir.y(), dir.z()};
  float inv[3];
  for (int a = 0; a < 3; ++a)
    inv[a] = 1.0f / (std::abs(d[a]) > 1e-30f ? d[a] : (d[a] < 0 ? -1e-30f : 1e-30f));
  for (int p : global_) {
    float t = t_max;
    float nw[3];
    if (intersectPrim(p, o, d, t_min, t, nw) && t < t_max)
      return true;
  }
  int stack[64];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& n = nodes_[stack[--sp]];
    float te;
    if (!slab(n.bmin, n.bmax, o, inv, t_min, t_max, te))
      continue;
    if (n.count > 0) {
      for (int k = 0; k < n.count; ++k) {
        const int p = order_[n.right_or_first + k];
        float t = t_max;
        float nw[3];
        float te;
        if (!slab(data_[p].bmin, data_[p].bmax, o, inv, t_min, t_max, te))
          continue;
        if (intersectPrim(p, o, d, t_min, t, nw) && t < t_max)
          return true;
      }
    } else {
      stack[sp++] = n.right_or_first;
      stack[sp++] = static_cast<int>(&n - nodes_.data()) + 1;
    }
  }
  return false;
}

double Scene::surfaceDistance(const Eigen::Vector3d& p) const
{
  double best = std::numeric_limits<double>::infinity();
  for (const Primitive& prim : primitives) {
    // The bounding-box distance is a lower bound: skip primitives that cannot be nearer.
    const Eigen::AlignedBox3d b = prim.bounds();
    if (b.exteriorDistance(p) >= best)
      continue;
    best = std::min(best, prim.surfaceDistance(p));
  }
  return best;
}

double Scene::clearance(const Eigen::Vector3d& p) const
{
  double best = std::numeric_limits<double>::infinity();
  for (const Primitive& prim : primitives) {
    if (prim.object_id < 0)
      continue; // the room shell is handled by isFree's bounds check
    best = std::min(best, prim.bounds().exteriorDistance(p));
  }
  return best;
}

bool Scene::isFree(const Eigen::Vector3d& p, double margin) const
{
  for (int a = 0; a < 3; ++a)
    if (p[a] < margin || p[a] > room_size[a] - margin)
      return false;
  return clearance(p) >= margin;
}

} // namespace synth
} // namespace pcl_dgr
