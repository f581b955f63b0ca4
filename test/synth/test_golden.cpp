// Golden checksums of the generator's output. The other synth tests check properties (inside the
// room, deterministic, varied), which a refactoring can keep while still changing the data; a
// training set made with the same seed must stay the same set, so any change of a single bit in
// the scenes or in a fused dataset fails here. When a change of the output is intended, bump
// kGeneratorVersion (dataset.h) and record the new constants.
//
// The constants hold for GCC on x86-64 without -march flags (as the project is built): another
// compiler may evaluate the random draws inside one argument list in another order.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

using namespace pcl_dgr::synth;

namespace {

/// FNV-1a 64 over the raw bytes of every value, in the order they are added.
class Fnv1a {
public:
  template <typename T>
  void add(const T& v)
  {
    static_assert(std::is_arithmetic<T>::value || std::is_enum<T>::value, "scalars only (no padding bytes)");
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    for (unsigned char b : bytes) {
      h_ ^= b;
      h_ *= 0x100000001B3ull;
    }
  }
  template <typename Derived>
  void addMatrix(const Eigen::DenseBase<Derived>& m)
  {
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        add(m(i, j));
  }
  void addString(const std::string& s)
  {
    add(static_cast<std::uint64_t>(s.size()));
    for (char c : s)
      add(c);
  }
  std::uint64_t value() const { return h_; }

private:
  std::uint64_t h_ = 0xCBF29CE484222325ull;
};

void hashScene(Fnv1a& h, const Scene& s)
{
  h.add(s.index);
  h.add(s.room_type);
  h.addMatrix(s.room_size);
  h.add(s.num_objects);
  h.add(static_cast<std::uint64_t>(s.primitives.size()));
  for (const Primitive& p : s.primitives) {
    h.add(p.shape);
    h.add(p.material);
    h.addMatrix(p.center);
    h.addMatrix(p.rotation);
    h.addMatrix(p.half_size);
    h.add(static_cast<std::uint64_t>(p.holes.size()));
    for (const Rect2& r : p.holes) {
      h.add(r.x0);
      h.add(r.y0);
      h.add(r.x1);
      h.add(r.y1);
    }
    h.add(p.object_id);
  }
}

} // namespace

TEST_CASE("Generated rooms match the golden checksums bit for bit", "[synth][scene][golden]")
{
  struct Golden {
    std::uint64_t seed;
    std::uint64_t hash;
  };
  // Obtained from the generator as of kGeneratorVersion 1.0.0.
  const Golden golden[] = {
      {0, 0x567d3c24d96b5d94ull},
      {7, 0xed09dd03dfd01847ull},
      {2024, 0xc89b6b11741990eaull},
  };
  std::set<RoomType> types;
  for (const Golden& g : golden) {
    const SceneGenerator gen(SceneParams(), g.seed);
    Fnv1a h;
    for (int i = 0; i < 8; ++i) {
      const Scene s = gen.makeScene(i);
      types.insert(s.room_type);
      hashScene(h, s);
    }
    INFO("seed " << g.seed << ": hash 0x" << std::hex << h.value());
    CHECK(h.value() == g.hash);
  }
  CHECK(types.size() == 4); // every room type's furnishing is covered
}

TEST_CASE("A tiny dataset matches its golden checksum bit for bit", "[synth][dataset][golden]")
{
  DatasetParams p;
  p.num_scenes = 1;
  p.fragments_per_scene = 3;
  p.frames_per_fragment = 3;
  p.num_pairs = 2;
  p.camera = CameraIntrinsics::kinect(80, 60);
  p.fusion.voxel_size = 0.02;
  p.threads = 2;
  REQUIRE(validate(p).empty());
  const Dataset d = generateDataset(p, 99);

  Fnv1a h;
  h.add(static_cast<std::uint64_t>(d.scenes.size()));
  for (const Scene& s : d.scenes)
    hashScene(h, s);
  h.add(static_cast<std::uint64_t>(d.fragments.size()));
  for (const Fragment& f : d.fragments) {
    h.add(f.scene);
    h.add(f.index);
    h.add(static_cast<std::uint64_t>(f.points.size()));
    for (const Eigen::Vector3f& q : f.points)
      h.addMatrix(q);
    h.addMatrix(f.pose);
    h.add(static_cast<std::uint64_t>(f.frame_poses.size()));
    for (const Eigen::Matrix4d& m : f.frame_poses)
      h.addMatrix(m);
    h.add(f.valid_fraction);
    h.addString(f.start_kind);
  }
  h.add(static_cast<std::uint64_t>(d.pairs.size()));
  for (const FragmentPair& q : d.pairs) {
    h.add(q.source);
    h.add(q.target);
    h.addMatrix(q.transform);
    h.add(q.overlap);
  }
  for (double e : d.bin_edges)
    h.add(e);
  for (int n : d.pairs_per_bin)
    h.add(n);
  for (int n : d.candidates_per_bin)
    h.add(n);
  h.add(static_cast<std::uint64_t>(d.candidate_pairs));

  CHECK(!d.fragments.empty());
  INFO("hash 0x" << std::hex << h.value() << ", " << d.fragments.size() << " fragments, " << d.pairs.size()
                 << " pairs");
  CHECK(h.value() == 0xa5eec2c0df439a44ull);
}
