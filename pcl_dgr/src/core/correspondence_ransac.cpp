#include <pcl_dgr/core/correspondence_ransac.h>

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include "../cpu_features.h"

#include <algorithm>
#include <memory>
#include <numeric>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace pcl_dgr {
namespace core {

namespace {

// Eight float lanes (GCC's vector extension): two SSE registers on baseline x86-64, one AVX2
// register where the CPU has it. The lane arithmetic is the same on both (no FMA), so a pose
// scores bit-identically whichever path runs it.
constexpr int kLanes = 8;
typedef float Lanes __attribute__((vector_size(kLanes * sizeof(float))));
typedef int IntLanes __attribute__((vector_size(kLanes * sizeof(int))));

// Points in structure-of-arrays float form, padded to whole lanes with points that are never
// inliers (far away, weight 0): scoring is the hot loop and runs eight correspondences at a time.
struct PointsSoA {
  std::vector<float> x, y, z;
  int padded = 0; ///< the number of points rounded up to whole lanes
  PointsSoA(const Eigen::Matrix3Xd& m, float pad) : padded((static_cast<int>(m.cols()) + kLanes - 1) / kLanes * kLanes)
  {
    x.assign(static_cast<size_t>(padded), pad);
    y.assign(static_cast<size_t>(padded), pad);
    z.assign(static_cast<size_t>(padded), pad);
    for (Eigen::Index i = 0; i < m.cols(); ++i) {
      x[static_cast<size_t>(i)] = static_cast<float>(m(0, i));
      y[static_cast<size_t>(i)] = static_cast<float>(m(1, i));
      z[static_cast<size_t>(i)] = static_cast<float>(m(2, i));
    }
  }
};

// Sources pad with the origin and targets with a point 1e15 away, so a padded correspondence's
// squared residual (about 1e30) is finite and above any threshold.
constexpr float kSourcePad = 0.0f, kTargetPad = 1e15f;

struct Score {
  double score = -1.0;
  int inliers = -1;
  double weight = 0.0;
  double sse = std::numeric_limits<double>::infinity();
  long long index = std::numeric_limits<long long>::max();

  // Higher score first, then lower squared error, then earlier hypothesis.
  bool betterThan(const Score& o) const
  {
    if (score != o.score)
      return score > o.score;
    if (sse != o.sse)
      return sse < o.sse;
    return index < o.index;
  }
};

constexpr int kChunk = 256;

// Lock-free maximum of a shared double (the best score so far, which only grows).
void raiseTo(std::atomic<double>& target, double value)
{
  double cur = target.load(std::memory_order_relaxed);
  while (value > cur && !target.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
  }
}

// The sums over [begin, end) (whole lanes) of a pose's inliers, their squared residuals and
// weights, each lane summing its own correspondences and the lanes added in a fixed order.
struct ChunkSums {
  int count = 0;
  double sse = 0.0, weight = 0.0;
};

inline ChunkSums sumChunk(const PointsSoA& src, const PointsSoA& tgt, const float* r, const float* t,
                          float threshold_sq, const float* weights, int begin, int end)
{
  IntLanes count = {};
  Lanes sse = {}, weight = {};
  // No helper functions of vector type here: passing one by value changes the ABI between the
  // baseline and AVX2 builds of this body (-Wpsabi).
  Lanes sx, sy, sz, tx, ty, tz, w;
  for (int i = begin; i < end; i += kLanes) {
    const std::size_t at = static_cast<std::size_t>(i);
    std::memcpy(&sx, &src.x[at], sizeof sx);
    std::memcpy(&sy, &src.y[at], sizeof sy);
    std::memcpy(&sz, &src.z[at], sizeof sz);
    std::memcpy(&tx, &tgt.x[at], sizeof tx);
    std::memcpy(&ty, &tgt.y[at], sizeof ty);
    std::memcpy(&tz, &tgt.z[at], sizeof tz);
    const Lanes ex = r[0] * sx + r[1] * sy + r[2] * sz + t[0] - tx;
    const Lanes ey = r[3] * sx + r[4] * sy + r[5] * sz + t[1] - ty;
    const Lanes ez = r[6] * sx + r[7] * sy + r[8] * sz + t[2] - tz;
    const Lanes d2 = ex * ex + ey * ey + ez * ez;
    const IntLanes in = d2 < threshold_sq; // all bits set where an inlier
    count -= in;
    sse += (Lanes)((IntLanes)d2 & in); // a vector cast reinterprets the bits: d2 or +0
    if (weights) {
      std::memcpy(&w, weights + i, sizeof w);
      weight += (Lanes)((IntLanes)w & in);
    }
  }
  ChunkSums out;
  for (int l = 0; l < kLanes; ++l) {
    out.count += count[l];
    out.sse += static_cast<double>(sse[l]);
    out.weight += static_cast<double>(weight[l]);
  }
  return out;
}

using SumChunkFunction = ChunkSums (*)(const PointsSoA&, const PointsSoA&, const float*, const float*, float,
                                       const float*, int, int);

ChunkSums sumChunkBaseline(const PointsSoA& src, const PointsSoA& tgt, const float* r, const float* t,
                           float threshold_sq, const float* weights, int begin, int end)
{
  return sumChunk(src, tgt, r, t, threshold_sq, weights, begin, end);
}

#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target("avx2"))) ChunkSums sumChunkAvx2(const PointsSoA& src, const PointsSoA& tgt, const float* r,
                                                       const float* t, float threshold_sq, const float* weights,
                                                       int begin, int end)
{
  return sumChunk(src, tgt, r, t, threshold_sq, weights, begin, end);
}
#endif

// AVX2 where the CPU has it; PCL_DGR_RANSAC_ISA=generic keeps the baseline build (the tests compare
// the two, which must agree bit for bit).
SumChunkFunction chooseSumChunk()
{
  const char* env = std::getenv("PCL_DGR_RANSAC_ISA");
  if (env && std::strcmp(env, "generic") == 0)
    return sumChunkBaseline;
#if defined(__GNUC__) && defined(__x86_64__)
  if (pcl_dgr::detail::cpuHasAvx2Fma())
    return sumChunkAvx2;
#endif
  return sumChunkBaseline;
}

// Scores a hypothesis: inliers, plus weight_score x their weights when weighted. Gives up (returns
// false) as soon as it cannot reach `must_reach`, which never changes the winner because
// `must_reach` only grows. `remaining[c]` bounds what the chunks from c on can still add.
// `weights`, when given, is padded like the points.
bool scoreHypothesis(SumChunkFunction sum_chunk, const PointsSoA& src, const PointsSoA& tgt, const Eigen::Matrix3d& R,
                     const Eigen::Vector3d& t, float threshold_sq, const float* weights, float weight_score,
                     const std::vector<double>& remaining, const std::atomic<double>& must_reach, Score& out)
{
  const float r[9] = {static_cast<float>(R(0, 0)), static_cast<float>(R(0, 1)), static_cast<float>(R(0, 2)),
                      static_cast<float>(R(1, 0)), static_cast<float>(R(1, 1)), static_cast<float>(R(1, 2)),
                      static_cast<float>(R(2, 0)), static_cast<float>(R(2, 1)), static_cast<float>(R(2, 2))};
  const float tf[3] = {static_cast<float>(t[0]), static_cast<float>(t[1]), static_cast<float>(t[2])};
  int count = 0;
  double sse = 0.0, weight = 0.0;
  for (int begin = 0, c = 0; begin < src.padded; begin += kChunk, ++c) {
    const ChunkSums chunk =
        sum_chunk(src, tgt, r, tf, threshold_sq, weights, begin, std::min(src.padded, begin + kChunk));
    count += chunk.count;
    sse += chunk.sse;
    weight += chunk.weight;
    if (count + weight_score * weight + remaining[static_cast<std::size_t>(c) + 1] <
        must_reach.load(std::memory_order_relaxed))
      return false;
  }
  out.score = count + weight_score * weight;
  out.inliers = count;
  out.weight = weight;
  out.sse = sse;
  return true;
}

bool edgeLengthsAgree(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const int* idx, int k,
                      double similarity)
{
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b) {
      const double ds = (source.col(idx[a]) - source.col(idx[b])).norm();
      const double dt = (target.col(idx[a]) - target.col(idx[b])).norm();
      if (std::min(ds, dt) < similarity * std::max(ds, dt))
        return false;
    }
  return true;
}

Eigen::Matrix3Xd gather(const Eigen::Matrix3Xd& m, const std::vector<int>& idx)
{
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(idx.size()));
  for (size_t i = 0; i < idx.size(); ++i)
    out.col(static_cast<Eigen::Index>(i)) = m.col(idx[i]);
  return out;
}

std::vector<int> inliersOf(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& T,
                           double threshold, double* sse)
{
  std::vector<int> idx;
  *sse = 0.0;
  const double thr2 = threshold * threshold;
  for (Eigen::Index i = 0; i < source.cols(); ++i) {
    const double d2 = (T.apply(source.col(i)) - target.col(i)).squaredNorm();
    if (d2 < thr2) {
      idx.push_back(static_cast<int>(i));
      *sse += d2;
    }
  }
  return idx;
}

} // namespace

RansacResult correspondenceRansac(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                  const RansacOptions& options, const std::vector<float>* weights)
{
  RansacResult result;
  const int n = static_cast<int>(source.cols());
  const int k = options.sample_size;
  if (target.cols() != n || n < 3 || k < 3 || k > 16 || options.max_hypotheses <= 0 ||
      !(options.inlier_threshold > 0.0) || !source.allFinite() || !target.allFinite())
    return result;
  if (weights && weights->size() != static_cast<std::size_t>(n))
    return result;

  // Guidance: cumulative weights for proportional draws; without usable weights, uniform draws.
  std::vector<double> cdf;
  double total_weight = 0.0;
  if (weights) {
    cdf.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const float w = (*weights)[static_cast<std::size_t>(i)];
      total_weight += std::isfinite(w) && w > 0.0f ? static_cast<double>(w) : 0.0;
      cdf[static_cast<std::size_t>(i)] = total_weight;
    }
  }
  const bool guided = total_weight > 0.0;
  const double uniform_share = guided ? std::clamp(options.uniform_share, 0.0, 1.0) : 1.0;
  const float weight_score = guided ? static_cast<float>(std::max(0.0, options.weight_score)) : 0.0f;
  std::vector<float> clean_weights;
  if (guided) {
    clean_weights.assign(static_cast<std::size_t>((n + kLanes - 1) / kLanes * kLanes), 0.0f);
    for (int i = 0; i < n; ++i) {
      const float w = (*weights)[static_cast<std::size_t>(i)];
      clean_weights[static_cast<std::size_t>(i)] = std::isfinite(w) && w > 0.0f ? std::min(w, 1.0f) : 0.0f;
    }
  }
  const float* score_weights = guided ? clean_weights.data() : nullptr;
  // remaining[c]: the most that chunks c, c+1, ... can add to a score.
  const int chunks = (n + kChunk - 1) / kChunk;
  std::vector<double> remaining(static_cast<std::size_t>(chunks) + 1, 0.0);
  for (int c = chunks - 1; c >= 0; --c) {
    double add = 0.0;
    for (int i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i)
      add += 1.0 + (score_weights ? weight_score * score_weights[i] : 0.0);
    remaining[static_cast<std::size_t>(c)] = remaining[static_cast<std::size_t>(c) + 1] + add;
  }
  auto drawSample = [&](long long h, int* idx) {
    CounterRng rng(options.seed, static_cast<std::uint64_t>(h));
    const bool uniform = uniform_share >= 1.0 || rng.uniform() < uniform_share;
    for (int j = 0; j < k; ++j) {
      if (uniform) {
        idx[j] = static_cast<int>(rng.uniformIndex(static_cast<std::uint64_t>(n)));
      } else {
        const auto it = std::upper_bound(cdf.begin(), cdf.end(), rng.uniform() * total_weight);
        idx[j] = std::min(n - 1, static_cast<int>(it - cdf.begin()));
      }
    }
  };

  const PointsSoA src(source, kSourcePad), tgt(target, kTargetPad);
  const SumChunkFunction sum_chunk = chooseSumChunk();
  // The pre-test subsets: prefixes of one fixed, well-spread order of the correspondences (a
  // multiplicative stride), so the test is deterministic and any prefix samples the whole set.
  const bool pretest = options.pretest_min_correspondences > 0 && n >= options.pretest_min_correspondences &&
                       options.pretest_size > 0 && options.pretest_size < n / 4;
  auto pretestSubset = [&](int m, Eigen::Matrix3Xd& s_out, Eigen::Matrix3Xd& t_out) {
    // A stride near n / golden ratio, coprime with n, visits every correspondence once per n steps.
    long long stride = std::max(1LL, static_cast<long long>(0.6180339887 * n));
    while (std::gcd(stride, static_cast<long long>(n)) != 1)
      ++stride;
    s_out.resize(3, m);
    t_out.resize(3, m);
    long long i = 0;
    for (int j = 0; j < m; ++j, i = (i + stride) % n) {
      s_out.col(j) = source.col(static_cast<Eigen::Index>(i));
      t_out.col(j) = target.col(static_cast<Eigen::Index>(i));
    }
  };
  int pretest_m = 0;
  Eigen::Matrix3Xd pretest_source, pretest_target;
  std::unique_ptr<PointsSoA> pre_src, pre_tgt;
  std::vector<double> pre_remaining;
  const std::atomic<double> pre_no_bound{-1.0};
  const float thr2 = static_cast<float>(options.inlier_threshold * options.inlier_threshold);
  const double thr2d = options.inlier_threshold * options.inlier_threshold;
  const Eigen::VectorXd unit = Eigen::VectorXd::Ones(k);
  const long long block = 1024;

  Score best;
  std::atomic<double> must_reach{static_cast<double>(k)};
  std::atomic<long long> scored{0};
  long long generated = 0;
  const long long total = options.max_hypotheses;

  while (generated < total) {
    const long long begin = generated, end = std::min(total, generated + block);
    Score block_best;
    // What a hypothesis must count on the pre-test subset to go on, from the best pose of the
    // blocks before this one (never from this block's, whose order depends on the threads): to
    // beat score S it needs at least S / (1 + weight_score) inliers among the n.
    // The subset is large enough that 60 inliers are expected of such a hypothesis (at least
    // pretest_size), and the test is skipped when that would be a quarter of all correspondences.
    double pretest_needed = -1.0;
    if (pretest && best.inliers > 0) {
      const double q = std::min(1.0, best.score / ((1.0 + weight_score) * n));
      const double wanted = std::max(static_cast<double>(options.pretest_size), std::ceil(60.0 / q));
      if (wanted <= n / 4) {
        const int m = static_cast<int>(wanted);
        if (m != pretest_m) {
          pretestSubset(m, pretest_source, pretest_target);
          pre_src = std::make_unique<PointsSoA>(pretest_source, kSourcePad);
          pre_tgt = std::make_unique<PointsSoA>(pretest_target, kTargetPad);
          pre_remaining.assign(static_cast<std::size_t>((m + kChunk - 1) / kChunk) + 1, 0.0);
          pretest_m = m;
        }
        pretest_needed = m * q - 3.0 * std::sqrt(m * q * (1.0 - q)) - 1.0;
      }
    }
#pragma omp parallel
    {
      Score local;
      long long local_scored = 0;
      int idx[16];
      Eigen::Matrix3Xd xs(3, k), ys(3, k);
#pragma omp for schedule(static) nowait
      for (long long h = begin; h < end; ++h) {
        drawSample(h, idx);
        if (options.edge_length_similarity > 0.0 &&
            !edgeLengthsAgree(source, target, idx, k, options.edge_length_similarity))
          continue;
        for (int j = 0; j < k; ++j) {
          xs.col(j) = source.col(idx[j]);
          ys.col(j) = target.col(idx[j]);
        }
        const ProcrustesResult fit = weightedProcrustes(xs, ys, unit);
        if (!fit.ok())
          continue;
        if (options.edge_length_similarity > 0.0) {
          // Open3D's distance checker: every sampled pair must be an inlier of its own model.
          bool all_in = true;
          for (int j = 0; j < k && all_in; ++j)
            all_in = (fit.transform.apply(xs.col(j)) - ys.col(j)).squaredNorm() < thr2d;
          if (!all_in)
            continue;
        }
        if (pretest_needed > 0.0) {
          Score pre;
          scoreHypothesis(sum_chunk, *pre_src, *pre_tgt, fit.transform.rotation, fit.transform.translation, thr2,
                          nullptr, 0.0f, pre_remaining, pre_no_bound, pre);
          if (pre.inliers < pretest_needed)
            continue;
        }
        ++local_scored;
        Score s;
        s.index = h;
        if (!scoreHypothesis(sum_chunk, src, tgt, fit.transform.rotation, fit.transform.translation, thr2,
                             score_weights, weight_score, remaining, must_reach, s))
          continue;
        if (s.betterThan(local)) {
          local = s;
          raiseTo(must_reach, s.score);
        }
      }
      scored += local_scored;
#pragma omp critical(pcl_dgr_ransac_merge)
      if (local.betterThan(block_best))
        block_best = local;
    }
    if (block_best.betterThan(best))
      best = block_best;
    generated = end;

    // Stop once a better all-inlier sample would most likely have been drawn already: the chance
    // that one draw is an inlier of the best pose mixes the uniform and the weighted draws.
    if (options.confidence < 1.0 && best.inliers > 0 && generated >= options.min_hypotheses) {
      double q = static_cast<double>(best.inliers) / n;
      if (guided)
        q = uniform_share * q + (1.0 - uniform_share) * std::min(1.0, best.weight / total_weight);
      const double p_all = std::pow(q, k);
      if (p_all >= 1.0)
        break;
      if (p_all > 0.0) {
        const double needed = std::log(1.0 - options.confidence) / std::log(1.0 - p_all);
        if (static_cast<double>(generated) >= needed)
          break;
      }
    }
  }

  result.hypotheses_generated = static_cast<int>(generated);
  result.hypotheses_scored = static_cast<int>(scored.load());
  if (best.inliers < k)
    return result;

  // Regenerate the winning hypothesis (cheaper than storing every model).
  {
    int idx[16];
    drawSample(best.index, idx);
    Eigen::Matrix3Xd xs(3, k), ys(3, k);
    for (int j = 0; j < k; ++j) {
      xs.col(j) = source.col(idx[j]);
      ys.col(j) = target.col(idx[j]);
    }
    result.transform = weightedProcrustes(xs, ys, unit).transform;
  }
  double sse = 0.0;
  result.inliers = inliersOf(source, target, result.transform, options.inlier_threshold, &sse);
  if (options.refine_on_inliers) {
    for (int round = 0; round < 5 && result.inliers.size() >= 3; ++round) {
      const Eigen::Matrix3Xd xs = gather(source, result.inliers), ys = gather(target, result.inliers);
      const ProcrustesResult fit =
          weightedProcrustes(xs, ys, Eigen::VectorXd::Ones(static_cast<Eigen::Index>(result.inliers.size())));
      if (!fit.ok())
        break;
      double new_sse = 0.0;
      std::vector<int> new_inliers = inliersOf(source, target, fit.transform, options.inlier_threshold, &new_sse);
      if (new_inliers.size() < result.inliers.size() || (new_inliers.size() == result.inliers.size() && new_sse >= sse))
        break;
      result.transform = fit.transform;
      result.inliers = std::move(new_inliers);
      sse = new_sse;
    }
  }
  result.num_inliers = static_cast<int>(result.inliers.size());
  result.fitness = static_cast<double>(result.num_inliers) / n;
  result.inlier_rmse = result.num_inliers > 0 ? std::sqrt(sse / result.num_inliers) : 0.0;
  result.score = best.score;
  result.ok = result.num_inliers >= k;
  return result;
}

double weightedSupport(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const Eigen::VectorXd& weights,
                       const RigidTransform& transform, double threshold)
{
  const double thr2 = threshold * threshold;
  double support = 0.0;
  for (Eigen::Index i = 0; i < source.cols(); ++i)
    if (weights[i] > 0.0 && (transform.apply(source.col(i)) - target.col(i)).squaredNorm() < thr2)
      support += weights[i];
  return support;
}

WeightedConsensusResult weightedConsensus(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                          const Eigen::VectorXd& weights, double threshold, int hypotheses,
                                          int sample_size, std::uint64_t seed)
{
  WeightedConsensusResult best;
  const Eigen::Index n = source.cols();
  if (target.cols() != n || weights.size() != n || n < sample_size || sample_size < 3 || hypotheses <= 0 ||
      !(threshold > 0.0))
    return best;
  // Cumulative weights for sampling proportionally to w.
  std::vector<double> cdf(static_cast<std::size_t>(n));
  double total = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    total += std::max(0.0, weights[i]);
    cdf[static_cast<std::size_t>(i)] = total;
  }
  if (!(total > 0.0))
    return best;
  const PointsSoA src(source, kSourcePad), tgt(target, kTargetPad);
  const float thr2 = static_cast<float>(threshold * threshold);
  std::vector<double> support(static_cast<std::size_t>(hypotheses), -1.0);
  std::vector<RigidTransform> models(static_cast<std::size_t>(hypotheses));
  const Eigen::VectorXd unit = Eigen::VectorXd::Ones(sample_size);
#pragma omp parallel for schedule(static)
  for (int h = 0; h < hypotheses; ++h) {
    CounterRng rng(seed ^ 0x5EEDull, static_cast<std::uint64_t>(h));
    Eigen::Matrix3Xd xs(3, sample_size), ys(3, sample_size);
    for (int j = 0; j < sample_size; ++j) {
      const double u = rng.uniform() * total;
      const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
      const Eigen::Index i = std::min<Eigen::Index>(n - 1, static_cast<Eigen::Index>(it - cdf.begin()));
      xs.col(j) = source.col(i);
      ys.col(j) = target.col(i);
    }
    const ProcrustesResult fit = weightedProcrustes(xs, ys, unit);
    if (!fit.ok())
      continue;
    const Eigen::Matrix3f R = fit.transform.rotation.cast<float>();
    const Eigen::Vector3f t = fit.transform.translation.cast<float>();
    double s = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const float ex = R(0, 0) * src.x[k] + R(0, 1) * src.y[k] + R(0, 2) * src.z[k] + t[0] - tgt.x[k];
      const float ey = R(1, 0) * src.x[k] + R(1, 1) * src.y[k] + R(1, 2) * src.z[k] + t[1] - tgt.y[k];
      const float ez = R(2, 0) * src.x[k] + R(2, 1) * src.y[k] + R(2, 2) * src.z[k] + t[2] - tgt.z[k];
      if (ex * ex + ey * ey + ez * ez < thr2)
        s += weights[i];
    }
    support[static_cast<std::size_t>(h)] = s;
    models[static_cast<std::size_t>(h)] = fit.transform;
  }
  for (int h = 0; h < hypotheses; ++h)
    if (support[static_cast<std::size_t>(h)] > best.support) { // first best wins ties: deterministic
      best.support = support[static_cast<std::size_t>(h)];
      best.transform = models[static_cast<std::size_t>(h)];
      best.ok = true;
    }
  return best;
}

} // namespace core
} // namespace pcl_dgr
