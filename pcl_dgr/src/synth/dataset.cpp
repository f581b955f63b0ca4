// Dataset pipeline: clip planning, rendering + fusion of fragments, overlap-controlled pairs.
#include <pcl_dgr/omp_threads.h>
#include <pcl_dgr/synth/parallel.h>
#include "progress.h"

#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/synth/overlap.h>
#include <pcl_dgr/synth/random.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {

using detail::checkPairSampling;
using detail::report;
using detail::runTasks;
using detail::secondsSince;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

int fragmentsPerScene(const DatasetParams& p)
{
  return p.fragments_per_scene > 0 ? p.fragments_per_scene : autoFragmentsPerScene(p);
}

Eigen::AlignedBox3d worldBounds(const Fragment& f)
{
  Eigen::AlignedBox3d local;
  for (const Eigen::Vector3f& p : f.points)
    local.extend(p.cast<double>());
  Eigen::AlignedBox3d world;
  if (local.isEmpty())
    return world;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner = local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    world.extend((f.pose * corner.homogeneous()).head<3>());
  }
  return world;
}

Eigen::Matrix4d smallMotion(Rng& rng, double sigma_t, double sigma_r)
{
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d w(rng.normal(0, sigma_r), rng.normal(0, sigma_r), rng.normal(0, sigma_r));
  if (w.norm() > 0)
    m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(rng.normal(0, sigma_t), rng.normal(0, sigma_t), rng.normal(0, sigma_t));
  return m;
}

struct Candidate {
  int source, target, scene;
  double estimate;
};

} // namespace

std::string validate(const DatasetParams& p)
{
  std::ostringstream e;
  if (p.num_scenes < 1)
    e << "num_scenes must be >= 1; ";
  if (p.fragments_per_scene < 0 || p.fragments_per_scene == 1)
    e << "fragments_per_scene must be 0 (auto) or >= 2; ";
  if (p.frames_per_fragment < 1 || p.frames_per_fragment > 1000)
    e << "frames_per_fragment must be in [1, 1000]; ";
  checkPairSampling(e, p.num_pairs, p.min_overlap, p.max_overlap, p.bin_width);
  if (!(p.overlap_threshold > 0))
    e << "overlap_threshold must be > 0; ";
  if (!(p.fusion.voxel_size >= 0.001 && p.fusion.voxel_size <= 0.2))
    e << "fusion voxel must be in [0.001, 0.2] m; ";
  if (p.camera.width < 8 || p.camera.height < 8 || !(p.camera.fx > 0) || !(p.camera.fy > 0))
    e << "bad camera intrinsics; ";
  if (p.threads < 0)
    e << "threads must be >= 0; ";
  for (int a = 0; a < 3; ++a)
    if (!(p.scene.min_size[a] > 0 && p.scene.min_size[a] <= p.scene.max_size[a]))
      e << "bad room size range; ";
  if (p.scene.min_size.x() < 2.0 || p.scene.min_size.y() < 2.0 || p.scene.min_size.z() < 2.0)
    e << "rooms must be at least 2 m in every dimension; ";
  if (p.trajectory.min_height > p.trajectory.max_height)
    e << "camera min_height > max_height; ";
  std::string s = e.str();
  if (s.size() >= 2)
    s.resize(s.size() - 2);
  return s;
}

int autoFragmentsPerScene(const DatasetParams& p)
{
  // Enough ordered pairs per scene for the even spread over the bins: a scene with M fragments
  // gives M(M-1) candidates, of which about 80 % have an overlap in [0.1, 0.9]; the emptiest
  // 10 % bin gets about a tenth of them. Ask for 3x the pairs per scene, plus margin.
  const double per_scene = std::ceil(static_cast<double>(std::max(1, p.num_pairs)) / std::max(1, p.num_scenes));
  const int m = static_cast<int>(std::ceil(std::sqrt(3.0 * per_scene))) + 2;
  return std::max(6, std::min(60, m));
}

std::vector<std::vector<Eigen::Matrix4d>> planClips(const Scene& scene, const DatasetParams& p, std::uint64_t seed,
                                                    std::vector<std::string>* kinds)
{
  Rng rng(hashKey(seed, 0xC11B5, static_cast<std::uint64_t>(scene.index)));
  const int m = fragmentsPerScene(p);
  std::vector<std::vector<Eigen::Matrix4d>> clips;
  std::vector<Eigen::Matrix4d> starts;
  if (kinds)
    kinds->clear();
  const TrajectoryParams relaxed = relaxedViewChecks(p.trajectory);
  for (int k = 0; k < m; ++k) {
    Eigen::Matrix4d start = Eigen::Matrix4d::Identity();
    std::string kind;
    bool ok = false;
    if (k > 0 && rng.bernoulli(p.revisit_probability)) {
      const int base = rng.uniformInt(0, k - 1);
      const double magnitude = rng.uniform(0.02, 1.0);
      ok = perturbViewpoint(scene, starts[base], magnitude, p.revisit_max_shift, p.revisit_max_turn_deg, p.trajectory,
                            rng, start);
      kind = "revisit";
    } else if (k > 0 && rng.bernoulli(p.continue_probability)) {
      start = clips.back().back();
      ok = acceptableView(scene, start, relaxed);
      kind = "continue";
    }
    if (!ok) {
      ok = sampleViewpoint(scene, p.trajectory, rng, start);
      kind = "fresh";
    }
    if (!ok)
      ok = sampleViewpoint(scene, relaxed, rng, start, 2000);
    if (!ok) {
      std::ostringstream e;
      e << "synth: no acceptable camera viewpoint in scene " << scene.index << " (room " << scene.room_size.transpose()
        << "); the room may be too full";
      throw std::runtime_error(e.str());
    }
    starts.push_back(start);
    clips.push_back(makeClip(scene, start, p.frames_per_fragment, p.trajectory, rng));
    if (kinds)
      kinds->push_back(kind);
  }
  return clips;
}

Fragment scanFragment(const Scene& scene, int fragment_index, const std::vector<Eigen::Matrix4d>& poses,
                      const DatasetParams& p, std::uint64_t seed)
{
  if (poses.empty())
    throw std::invalid_argument("scanFragment: no frames");
  const std::size_t nf = poses.size();
  SensorParams sensor = p.sensor;
  sensor.sensor_seed = hashKey(p.sensor.sensor_seed, seed); // one physical sensor per dataset
  std::vector<DepthFrame> frames(nf);
  const std::uint64_t scene_id = static_cast<std::uint64_t>(scene.index);
  const std::uint64_t frag_id = static_cast<std::uint64_t>(fragment_index);
#pragma omp parallel for schedule(dynamic, 1) if (!detail::inParallel())
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(nf); ++k)
    frames[k] =
        renderDepth(scene, poses[k], p.camera, sensor, hashKey(seed, scene_id, frag_id, static_cast<std::uint64_t>(k)));

  // Tracking drift: the fusion uses P_k * E_k with E_0 = I and E_k a random walk.
  Rng drift(hashKey(seed, scene_id, frag_id, 0xD71F7));
  std::vector<Eigen::Matrix4d> to_ref(nf);
  Eigen::Matrix4d err = Eigen::Matrix4d::Identity();
  const Eigen::Matrix4d ref_inv = poses[0].inverse();
  for (std::size_t k = 0; k < nf; ++k) {
    if (k > 0)
      err = err * smallMotion(drift, p.drift_translation, p.drift_rotation_deg * kDeg);
    to_ref[k] = ref_inv * poses[k] * err;
  }
  Fragment f;
  f.scene = scene.index;
  f.index = fragment_index;
  f.pose = poses[0];
  f.frame_poses = poses;
  double valid = 0;
  for (const DepthFrame& fr : frames)
    valid += fr.validFraction();
  f.valid_fraction = valid / nf;
  FusionParams fusion = p.fusion;
  fusion.max_depth = std::min(fusion.max_depth, sensor.max_range);
  f.points = fuseFrames(frames, to_ref, p.camera, fusion);
  if (p.max_points > 0 && f.points.size() > p.max_points) {
    // Deterministic random subset, kept in grid order.
    Rng rng(hashKey(seed, scene_id, frag_id, 0x5AB5E7));
    std::vector<std::uint32_t> idx(f.points.size());
    std::iota(idx.begin(), idx.end(), 0u);
    for (std::size_t i = 0; i < p.max_points; ++i) {
      const std::size_t j = i + static_cast<std::size_t>(rng.uniformInt(0, static_cast<int>(idx.size() - i - 1)));
      std::swap(idx[i], idx[j]);
    }
    idx.resize(p.max_points);
    std::sort(idx.begin(), idx.end());
    std::vector<Eigen::Vector3f> kept;
    kept.reserve(idx.size());
    for (std::uint32_t i : idx)
      kept.push_back(f.points[i]);
    f.points.swap(kept);
  }
  return f;
}

std::vector<Fragment> scanFragments(const Scene& scene, const DatasetParams& p, std::uint64_t seed,
                                    const ProgressCallback& progress)
{
  std::vector<std::string> kinds;
  const std::vector<std::vector<Eigen::Matrix4d>> clips = planClips(scene, p, seed, &kinds);
  std::vector<Fragment> out(clips.size());
  runTasks(
      clips.size(),
      [&](std::size_t k) {
        out[k] = scanFragment(scene, static_cast<int>(k), clips[k], p, seed);
        out[k].start_kind = kinds[k];
      },
      progress, "fragments");
  return out;
}

Eigen::Matrix4d relativeTransform(const Fragment& source, const Fragment& target)
{
  return target.pose.inverse() * source.pose;
}

std::vector<FragmentPair> makePairs(const std::vector<Fragment>& frags, const DatasetParams& p, std::uint64_t seed,
                                    Dataset* stats, const ProgressCallback& progress)
{
  const double thr = p.overlap_threshold;
  const int nb = std::max(1, static_cast<int>(std::lround((p.max_overlap - p.min_overlap) / p.bin_width)));
  const double bw = (p.max_overlap - p.min_overlap) / nb;
  auto binOf = [&](double o) -> int {
    if (o < p.min_overlap || o > p.max_overlap)
      return -1;
    return std::min(nb - 1, static_cast<int>((o - p.min_overlap) / bw));
  };
  std::map<int, std::vector<int>> by_scene;
  for (std::size_t i = 0; i < frags.size(); ++i)
    by_scene[frags[i].scene].push_back(static_cast<int>(i));
  std::vector<Eigen::AlignedBox3d> bounds(frags.size());
  for (std::size_t i = 0; i < frags.size(); ++i)
    bounds[i] = worldBounds(frags[i]);

  // 1. Estimated overlap of every ordered pair in each scene (every k-th source point).
  std::vector<Candidate> cands;
  std::size_t tested_pairs = 0, total_pairs = 0;
  for (const auto& sc : by_scene)
    total_pairs += sc.second.size() * (sc.second.size() - 1);
  for (const auto& sc : by_scene) {
    const std::vector<int>& ids = sc.second;
    std::vector<PointGrid> grids(ids.size());
#pragma omp parallel for schedule(dynamic, 1) if (!detail::inParallel())
    for (std::int64_t a = 0; a < static_cast<std::int64_t>(ids.size()); ++a)
      grids[a] = PointGrid(frags[ids[a]].points, thr);
    std::vector<std::pair<int, int>> jobs;
    for (std::size_t a = 0; a < ids.size(); ++a)
      for (std::size_t b = 0; b < ids.size(); ++b)
        if (a != b)
          jobs.push_back({static_cast<int>(a), static_cast<int>(b)});
    std::vector<double> est(jobs.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 4) if (!detail::inParallel())
    for (std::int64_t j = 0; j < static_cast<std::int64_t>(jobs.size()); ++j) {
      const Fragment& s = frags[ids[jobs[j].first]];
      const Fragment& t = frags[ids[jobs[j].second]];
      Eigen::AlignedBox3d bs = bounds[ids[jobs[j].first]], bt = bounds[ids[jobs[j].second]];
      if (bs.isEmpty() || bt.isEmpty())
        continue;
      bs.min().array() -= thr;
      bs.max().array() += thr;
      if (!bs.intersects(bt))
        continue;
      const std::size_t stride = std::max<std::size_t>(1, s.points.size() / 8000);
      est[j] = computeOverlap(s.points, grids[jobs[j].second], relativeTransform(s, t), thr, stride);
    }
    for (std::size_t j = 0; j < jobs.size(); ++j)
      if (est[j] > 0)
        cands.push_back({ids[jobs[j].first], ids[jobs[j].second], sc.first, est[j]});
    tested_pairs += jobs.size();
    report(progress, "overlaps", tested_pairs, total_pairs);
  }

  // 2. Per bin, a deterministic shuffled order that alternates between scenes.
  std::vector<std::vector<int>> bin_cands(nb);
  for (std::size_t c = 0; c < cands.size(); ++c) {
    const int b = binOf(cands[c].estimate);
    if (b >= 0)
      bin_cands[b].push_back(static_cast<int>(c));
  }
  for (int b = 0; b < nb; ++b) {
    std::vector<int>& v = bin_cands[b];
    Rng rng(hashKey(seed, 0xB1B5, static_cast<std::uint64_t>(b)));
    for (std::size_t i = v.size(); i > 1; --i)
      std::swap(v[i - 1], v[static_cast<std::size_t>(rng.uniformInt(0, static_cast<int>(i - 1)))]);
    std::map<int, int> seen;
    std::vector<std::pair<int, int>> ranked; // (rank within its scene, position)
    for (std::size_t i = 0; i < v.size(); ++i)
      ranked.push_back({seen[cands[v[i]].scene]++, static_cast<int>(i)});
    std::sort(ranked.begin(), ranked.end());
    std::vector<int> ordered;
    for (const auto& r : ranked)
      ordered.push_back(v[r.second]);
    v.swap(ordered);
  }

  // 3. Pick, verify with the exact overlap, and repeat for bins that are still short.
  std::vector<int> quota(nb, p.num_pairs / nb);
  for (int b = 0; b < p.num_pairs % nb; ++b)
    ++quota[b]; // the first bins get the remainder
  const std::vector<int> even_quota = quota;
  std::vector<std::size_t> cursor(nb, 0);
  std::vector<int> count(nb, 0);
  std::set<std::pair<int, int>> used;
  std::vector<FragmentPair> pairs;
  std::vector<int> pair_bin;
  for (int round = 0; round < 64; ++round) {
    std::vector<int> picks;
    for (int b = 0; b < nb; ++b) {
      int need = quota[b] - count[b];
      while (need > 0 && cursor[b] < bin_cands[b].size()) {
        const Candidate& c = cands[bin_cands[b][cursor[b]++]];
        const std::pair<int, int> key(std::min(c.source, c.target), std::max(c.source, c.target));
        if (used.count(key))
          continue;
        used.insert(key);
        picks.push_back(bin_cands[b][cursor[b] - 1]);
        --need;
      }
    }
    const int total = std::accumulate(count.begin(), count.end(), 0);
    if (picks.empty()) {
      if (total >= p.num_pairs)
        break;
      // Bins that ran dry hand their share to bins that still have candidates.
      bool any = false;
      int missing = p.num_pairs - total;
      for (int pass = 0; missing > 0 && pass < p.num_pairs + nb; ++pass) {
        const int b = pass % nb;
        if (cursor[b] < bin_cands[b].size()) {
          ++quota[b];
          --missing;
          any = true;
        }
      }
      if (!any)
        break;
      continue;
    }
    // Exact overlaps of the picks, grouped by target so that each grid is built once.
    std::map<int, std::vector<int>> by_target;
    for (std::size_t i = 0; i < picks.size(); ++i)
      by_target[cands[picks[i]].target].push_back(static_cast<int>(i));
    std::vector<int> targets;
    for (const auto& t : by_target)
      targets.push_back(t.first);
    std::vector<double> exact(picks.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 1) if (!detail::inParallel())
    for (std::int64_t ti = 0; ti < static_cast<std::int64_t>(targets.size()); ++ti) {
      const PointGrid grid(frags[targets[ti]].points, thr);
      for (int i : by_target.at(targets[ti])) {
        const Candidate& c = cands[picks[i]];
        exact[i] =
            computeOverlap(frags[c.source].points, grid, relativeTransform(frags[c.source], frags[c.target]), thr, 1);
      }
    }
    for (std::size_t i = 0; i < picks.size(); ++i) {
      const int b = binOf(exact[i]);
      if (b < 0)
        continue;
      const Candidate& c = cands[picks[i]];
      FragmentPair fp;
      fp.source = c.source;
      fp.target = c.target;
      fp.transform = relativeTransform(frags[c.source], frags[c.target]);
      fp.overlap = exact[i];
      pairs.push_back(fp);
      pair_bin.push_back(b);
      ++count[b];
    }
    report(progress, "pairs", std::min<std::size_t>(pairs.size(), static_cast<std::size_t>(p.num_pairs)),
           static_cast<std::size_t>(p.num_pairs));
  }
  // An exact overlap may land in a neighbouring bin: trim bins above their quota.
  if (static_cast<int>(pairs.size()) > p.num_pairs) {
    std::vector<char> keep(pairs.size(), 1);
    std::vector<int> c2 = count;
    int excess = static_cast<int>(pairs.size()) - p.num_pairs;
    for (std::size_t i = pairs.size(); i-- > 0 && excess > 0;)
      if (c2[pair_bin[i]] > quota[pair_bin[i]]) {
        keep[i] = 0;
        --c2[pair_bin[i]];
        --excess;
      }
    for (std::size_t i = pairs.size(); i-- > 0 && excess > 0;)
      if (keep[i]) {
        keep[i] = 0;
        --c2[pair_bin[i]];
        --excess;
      }
    std::vector<FragmentPair> kept;
    std::vector<int> kept_bin;
    for (std::size_t i = 0; i < pairs.size(); ++i)
      if (keep[i]) {
        kept.push_back(pairs[i]);
        kept_bin.push_back(pair_bin[i]);
      }
    pairs.swap(kept);
    pair_bin.swap(kept_bin);
    count = c2;
  }
  // Stable order for the output: by bin, then source, then target.
  std::vector<std::size_t> order(pairs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (pair_bin[a] != pair_bin[b])
      return pair_bin[a] < pair_bin[b];
    if (pairs[a].source != pairs[b].source)
      return pairs[a].source < pairs[b].source;
    return pairs[a].target < pairs[b].target;
  });
  std::vector<FragmentPair> sorted;
  sorted.reserve(pairs.size());
  for (std::size_t i : order)
    sorted.push_back(pairs[i]);

  if (stats) {
    stats->bin_edges.clear();
    for (int b = 0; b <= nb; ++b)
      stats->bin_edges.push_back(p.min_overlap + b * bw);
    stats->pairs_per_bin = count;
    stats->candidates_per_bin.assign(nb, 0);
    for (int b = 0; b < nb; ++b)
      stats->candidates_per_bin[b] = static_cast<int>(bin_cands[b].size());
    stats->candidate_pairs = cands.size();
    for (int b = 0; b < nb; ++b)
      if (count[b] < even_quota[b]) {
        std::ostringstream w;
        w << "overlap bin [" << stats->bin_edges[b] << ", " << stats->bin_edges[b + 1] << "): " << count[b] << " of "
          << even_quota[b] << " pairs (only " << bin_cands[b].size()
          << " candidates); add scenes or fragments per scene";
        stats->warnings.push_back(w.str());
      }
    if (static_cast<int>(sorted.size()) < p.num_pairs) {
      std::ostringstream w;
      w << "only " << sorted.size() << " of " << p.num_pairs << " pairs could be formed";
      stats->warnings.push_back(w.str());
    }
  }
  return sorted;
}

Dataset generateDataset(const DatasetParams& p, std::uint64_t seed, const ProgressCallback& progress)
{
  const std::string problem = validate(p);
  if (!problem.empty())
    throw std::invalid_argument("synth: " + problem);
  const ScopedOmpThreads guard(p.threads);
  Dataset d;
  auto t0 = std::chrono::steady_clock::now();
  const SceneGenerator gen(p.scene, seed);
  d.scenes.resize(p.num_scenes);
  std::vector<std::vector<std::vector<Eigen::Matrix4d>>> clips(p.num_scenes);
  std::vector<std::vector<std::string>> kinds(p.num_scenes);
  runTasks(static_cast<std::size_t>(p.num_scenes), [&](std::size_t s) {
    d.scenes[s] = gen.makeScene(static_cast<int>(s));
    clips[s] = planClips(d.scenes[s], p, seed, &kinds[s]);
  });
  d.seconds_scenes = secondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  std::vector<std::pair<int, int>> jobs;
  for (int s = 0; s < p.num_scenes; ++s)
    for (std::size_t k = 0; k < clips[s].size(); ++k)
      jobs.push_back({s, static_cast<int>(k)});
  d.fragments.resize(jobs.size());
  runTasks(
      jobs.size(),
      [&](std::size_t j) {
        const int s = jobs[j].first, k = jobs[j].second;
        d.fragments[j] = scanFragment(d.scenes[s], k, clips[s][k], p, seed);
        d.fragments[j].start_kind = kinds[s][k];
      },
      progress, "fragments");
  d.seconds_fragments = secondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  d.pairs = makePairs(d.fragments, p, seed, &d, progress);
  d.seconds_pairs = secondsSince(t0);
  return d;
}

} // namespace synth
} // namespace pcl_dgr
