// The public entry points of the room generator; the rooms themselves are built by
// detail::RoomBuilder (room_builder.h).
#include "room_builder.h"

#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/scene_generator.h>

namespace pcl_dgr {
namespace synth {

namespace detail {

// The order of the steps is the order of the random draws: changing it changes every room.
void RoomBuilder::build()
{
  chooseRoom();
  chooseOpenings();
  buildShell();
  furnish();
  wallDecor();
  ceilingLights();
  scene_.num_objects = next_id_;
}

} // namespace detail

SceneGenerator::SceneGenerator(const SceneParams& params, std::uint64_t seed) : params_(params), seed_(seed) {}

Scene SceneGenerator::makeScene(int index) const
{
  Scene scene;
  scene.index = index;
  Rng rng(hashKey(seed_, 0x5CE7E, static_cast<std::uint64_t>(index)));
  detail::RoomBuilder builder(params_, rng, scene);
  builder.build();
  scene.build();
  return scene;
}

} // namespace synth
} // namespace pcl_dgr
