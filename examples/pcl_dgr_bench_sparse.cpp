// pcl_dgr_bench_sparse: forward / training-step time and peak memory of the sparse engine's ResUNet
// presets on realistic 6-D correspondence sets built from a real scan.
//
// Every measurement runs in a forked child process so that its peak resident set (VmHWM) is its own;
// the parent never runs OpenMP code (libgomp does not survive fork() after use).
#include "common/cli.h"

#include <pcl_dgr/sparse/gemm.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/sparse/optimizer.h>
#include <pcl_dgr/sparse/resunet.h>

#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <unordered_set>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <time.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef PCL_DGR_DATA_DIR
#define PCL_DGR_DATA_DIR "../shared/data"
#endif

namespace sp = pcl_dgr::sparse;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;

struct Options {
  std::string data_dir = PCL_DGR_DATA_DIR;
  std::string scan = "3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply";
  std::string tmp_dir = "/tmp";
  double voxel = 0.05;
  std::vector<int> sizes = {1000, 5000, 20000, 100000};
  std::vector<double> outlier_rates = {0.9, 0.97};
  std::vector<int> threads = {1, 2};
  std::vector<std::string> presets = {"compact", "exact"};
  int exact_max_size = 100000;
  int train_max_size_compact = 100000;
  int train_max_size_exact = 5000;
  double min_seconds = 0.5; // per configuration, after the warm-up forward
  int max_repeats = 50;
  uint64_t seed = 7;
  bool json = false;
  bool quiet = false; ///< no progress lines on stderr
  bool stats = false;
  bool retain_memory = true;
  std::string isa; // "", "generic"
};

void usage(std::ostream& o)
{
  o << "Usage: pcl_dgr_bench_sparse [options]\n"
       "Measures forward time, one training step (forward + backward) and peak memory of the sparse\n"
       "engine's ResUNet presets (small, compact, exact ResUNetBN2C) on realistic 6-D correspondence sets:\n"
       "inliers from a rigidly moved real scan voxelised at --voxel, plus uniform outliers.\n\n"
       "Options:\n"
       "  --data-dir DIR        data folder (default " PCL_DGR_DATA_DIR ")\n"
       "  --scan PATH           scan relative to the data folder (default 3dmatch/.../cloud_bin_0.ply)\n"
       "  --voxel V             voxel size in metres (default 0.05)\n"
       "  --sizes LIST          correspondence counts (default 1000,5000,20000,100000)\n"
       "  --outlier-rates LIST  outlier fractions (default 0.9,0.97)\n"
       "  --threads LIST        OpenMP thread counts (default 1,2)\n"
       "  --presets LIST        small,compact,exact (default compact,exact; small is the shipped model's)\n"
       "  --exact-max-size N    largest N measured for the exact preset (default 100000)\n"
       "  --train-max-size N    largest N with a training step, small and compact presets (default 100000)\n"
       "  --exact-train-max N   largest N with a training step, exact preset (default 5000; 0 = none)\n"
       "  --min-seconds S       time spent repeating each forward after warm-up (default 0.5)\n"
       "  --tmp-dir DIR         where the random-initialised model files are written (default /tmp)\n"
       "  --seed S              random seed (default 7)\n"
       "  --isa NAME            cap the kernels: generic, avx2 (default: the best the CPU has)\n"
       "  --stats               also print points and kernel-map pairs per level\n"

       "  --no-retain-memory    do not call pcl_dgr::sparse::retainFreedMemory() (glibc returns freed\n"
       "                        memory to the system; each forward then pays fresh page faults)\n"
       "  --json                print JSON instead of a Markdown table\n"
       "  --quiet               no progress lines on stderr (errors only)\n"
       "  --version             print the version\n"
       "  --help                this text\n\n"
       "OpenMP threads wait passively (OMP_WAIT_POLICY=passive) unless OMP_WAIT_POLICY is set.\n"
       "Peak memory is the child process's VmHWM (peak resident set, includes the file-backed pages\n"
       "of the memory-mapped model) after loading the model and running the forwards; the training\n"
       "step's own peak is reported separately. Exit status: 0 success, 1 failure, 2 usage error.\n";
}

template <class T>
std::vector<T> parseList(const std::string& s, const char* what)
{
  std::vector<T> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::stringstream is(item);
    T v;
    if (!(is >> v) || !is.eof())
      throw std::invalid_argument(std::string("bad value '") + item + "' in " + what);
    out.push_back(v);
  }
  if (out.empty())
    throw std::invalid_argument(std::string("empty list for ") + what);
  return out;
}

Options parseArgs(const pcl_dgr_cli::Args& args)
{
  Options o;
  if (!args.positional().empty())
    throw pcl_dgr_cli::UsageError("unexpected argument '" + args.positional().front() + "'");
  o.data_dir = args.get("data-dir", o.data_dir);
  o.scan = args.get("scan", o.scan);
  if (args.has("voxel"))
    o.voxel = parseList<double>(args.get("voxel"), "--voxel").at(0);
  if (args.has("sizes"))
    o.sizes = parseList<int>(args.get("sizes"), "--sizes");
  if (args.has("outlier-rates"))
    o.outlier_rates = parseList<double>(args.get("outlier-rates"), "--outlier-rates");
  if (args.has("threads"))
    o.threads = parseList<int>(args.get("threads"), "--threads");
  if (args.has("presets")) {
    o.presets = pcl_dgr_cli::splitList(args.get("presets"));
    if (o.presets.empty())
      throw std::invalid_argument("empty list for --presets");
  }
  if (args.has("exact-max-size"))
    o.exact_max_size = parseList<int>(args.get("exact-max-size"), "--exact-max-size").at(0);
  if (args.has("train-max-size"))
    o.train_max_size_compact = parseList<int>(args.get("train-max-size"), "--train-max-size").at(0);
  if (args.has("exact-train-max"))
    o.train_max_size_exact = parseList<int>(args.get("exact-train-max"), "--exact-train-max").at(0);
  if (args.has("min-seconds"))
    o.min_seconds = parseList<double>(args.get("min-seconds"), "--min-seconds").at(0);
  o.tmp_dir = args.get("tmp-dir", o.tmp_dir);
  if (args.has("seed"))
    o.seed = parseList<uint64_t>(args.get("seed"), "--seed").at(0);
  o.isa = args.get("isa", o.isa);
  if (args.has("isa") && o.isa != "generic" && o.isa != "avx2" && o.isa != "avx512")
    throw pcl_dgr_cli::UsageError("--isa takes generic, avx2 or avx512");
  o.retain_memory = !args.has("no-retain-memory");
  o.stats = args.has("stats");
  o.json = args.has("json");
  o.quiet = args.has("quiet") || o.json;
  for (int n : o.sizes)
    if (n < 10 || n > 2000000)
      throw std::invalid_argument("sizes must be in 10..2000000");
  for (double r : o.outlier_rates)
    if (!(r >= 0.0 && r < 1.0))
      throw std::invalid_argument("outlier rates must be in [0, 1)");
  for (int t : o.threads)
    if (t < 1 || t > 256)
      throw std::invalid_argument("thread counts must be in 1..256");
  for (const auto& p : o.presets)
    if (p != "small" && p != "compact" && p != "exact")
      throw std::invalid_argument("unknown preset '" + p + "' (small, compact, exact)");
  if (!(o.voxel > 0.0))
    throw std::invalid_argument("--voxel must be > 0");
  return o;
}

// ---- data --------------------------------------------------------------------------------------

struct Voxel3 {
  int32_t x, y, z;
};

Voxel3 voxelOf(const Eigen::Vector3d& p, double v)
{
  return {static_cast<int32_t>(std::floor(p.x() / v)), static_cast<int32_t>(std::floor(p.y() / v)),
          static_cast<int32_t>(std::floor(p.z() / v))};
}

// First point per voxel, in input order (DGR's quantisation).
std::vector<Eigen::Vector3d> voxelise(const std::vector<Eigen::Vector3d>& pts, double v)
{
  std::unordered_set<uint64_t> seen;
  seen.reserve(pts.size() / 4 + 16);
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts) {
    const Voxel3 q = voxelOf(p, v);
    const uint64_t key = (static_cast<uint64_t>(static_cast<uint32_t>(q.x) & 0x1FFFFF) << 42) |
                         (static_cast<uint64_t>(static_cast<uint32_t>(q.y) & 0x1FFFFF) << 21) |
                         (static_cast<uint64_t>(static_cast<uint32_t>(q.z) & 0x1FFFFF));
    if (seen.insert(key).second)
      out.push_back(p);
  }
  return out;
}

struct CorrespondenceSet {
  int n = 0;
  double outlier_rate = 0;
  std::vector<int32_t> coords; // n x 6
  int inliers = 0;
};

Eigen::Matrix3d randomRotation(std::mt19937_64& rng)
{
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  return q.toRotationMatrix();
}

// Inliers: source voxel of scan point p paired with the voxel of T p; outliers: a source voxel
// paired with a uniformly random voxel of the target's bounding box. Source voxels are unique.
// When N exceeds the voxelised scan, tiles of the scan (random yaw, small jitter) are laid side by
// side, which keeps the 5 cm surface density of a real scene.
CorrespondenceSet makeSet(const std::vector<Eigen::Vector3d>& scan_vox, const std::vector<Eigen::Vector3d>& scan, int n,
                          double outlier_rate, double v, uint64_t seed)
{
  std::mt19937_64 rng(seed * 7919 + static_cast<uint64_t>(n) * 31 + static_cast<uint64_t>(outlier_rate * 1000));
  std::vector<Eigen::Vector3d> src = scan_vox;
  if (static_cast<int>(src.size()) < n) {
    Eigen::Vector3d lo = scan[0], hi = scan[0];
    for (const auto& p : scan) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d ext = hi - lo;
    const double pitch = std::max(ext.x(), ext.y()) * 1.5 + 0.5;
    std::normal_distribution<double> jitter(0.0, 0.005);
    std::uniform_real_distribution<double> yaw(0.0, 2.0 * M_PI);
    const int per_tile = static_cast<int>(std::max<size_t>(1, scan_vox.size()));
    for (int tiles = (n + per_tile - 1) / per_tile + 1;; ++tiles) {
      const int grid = 1 + static_cast<int>(std::sqrt(static_cast<double>(tiles)));
      std::vector<Eigen::Vector3d> all;
      all.reserve(scan.size() / 4 * static_cast<size_t>(tiles));
      for (int tile = 0; tile < tiles; ++tile) {
        const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
        const Eigen::Vector3d c = (lo + hi) / 2;
        const Eigen::Vector3d tt((tile % grid) * pitch, (tile / grid) * pitch, 0.0);
        // Every 4th point still covers each 5 cm voxel of the surface (about 50 points per voxel).
        for (size_t i = 0; i < scan.size(); i += 4)
          all.push_back(Rz * (scan[i] - c) + tt + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
      }
      src = voxelise(all, v);
      if (static_cast<int>(src.size()) >= n)
        break;
    }
  }
  // Random subset of n voxels, kept in voxel order.
  std::vector<int> idx(src.size());
  for (size_t i = 0; i < idx.size(); ++i)
    idx[i] = static_cast<int>(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(static_cast<size_t>(n));
  std::sort(idx.begin(), idx.end());

  const Eigen::Matrix3d R = randomRotation(rng);
  std::uniform_real_distribution<double> ut(-1.0, 1.0);
  const Eigen::Vector3d t(ut(rng), ut(rng), ut(rng));
  std::vector<Voxel3> tgt(static_cast<size_t>(n));
  Voxel3 tlo{INT32_MAX, INT32_MAX, INT32_MAX}, thi{INT32_MIN, INT32_MIN, INT32_MIN};
  for (int i = 0; i < n; ++i) {
    tgt[static_cast<size_t>(i)] = voxelOf(R * src[static_cast<size_t>(idx[static_cast<size_t>(i)])] + t, v);
    const Voxel3& q = tgt[static_cast<size_t>(i)];
    tlo = {std::min(tlo.x, q.x), std::min(tlo.y, q.y), std::min(tlo.z, q.z)};
    thi = {std::max(thi.x, q.x), std::max(thi.y, q.y), std::max(thi.z, q.z)};
  }
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::uniform_int_distribution<int32_t> bx(tlo.x, thi.x), by(tlo.y, thi.y), bz(tlo.z, thi.z);
  CorrespondenceSet set;
  set.n = n;
  set.outlier_rate = outlier_rate;
  set.coords.resize(static_cast<size_t>(n) * 6);
  for (int i = 0; i < n; ++i) {
    const Voxel3 s = voxelOf(src[static_cast<size_t>(idx[static_cast<size_t>(i)])], v);
    Voxel3 q = tgt[static_cast<size_t>(i)];
    if (u01(rng) < outlier_rate)
      q = {bx(rng), by(rng), bz(rng)};
    else
      ++set.inliers;
    const int32_t row[6] = {s.x, s.y, s.z, q.x, q.y, q.z};
    std::copy(row, row + 6, set.coords.begin() + static_cast<long>(i) * 6);
  }
  return set;
}

// ---- measurement -------------------------------------------------------------------------------

long procStatusKb(const char* key)
{
  std::ifstream f("/proc/self/status");
  std::string line;
  const size_t n = std::strlen(key);
  while (std::getline(f, line))
    if (line.compare(0, n, key) == 0)
      return std::strtol(line.c_str() + n + 1, nullptr, 10);
  return -1;
}

struct Result {
  char preset[16] = {0};
  int n = 0;
  double outlier_rate = 0;
  int threads = 0;
  int64_t params = 0;
  double load_ms = 0;
  double first_ms = 0;   // first forward (cold: page faults of the mapped weights)
  double forward_ms = 0; // median of the repeated forwards
  double forward_min_ms = 0;
  double forward_cpu_ms = 0; // process CPU time per forward (median)
  double map_ms = 0;         // coordinate sets, neighbour indexes and kernel maps of one forward (median)
  int repeats = 0;
  double train_ms = -1; // forward(training) + backward, median
  double optim_ms = -1; // zeroGrad + SGD step (momentum 0.8, weight decay 1e-4), median (compact only)
  long rss_start_kb = 0;
  long rss_peak_kb = 0; // after load + forwards
  long rss_train_peak_kb = -1;
  int64_t points[8] = {0};
  int64_t pairs_block[8] = {0};
  int64_t pairs_down[8] = {0};
  char isa[16] = {0};
  char error[256] = {0};
};

double nowMs()
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU time of the whole process (all threads): with one thread, the forward's own cost even when
// other work shares the machine.
double cpuMs()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

Result measure(const Options& o, const std::string& preset, const std::string& model_path, const CorrespondenceSet& set,
               int threads, bool train)
{
  Result r;
  std::snprintf(r.preset, sizeof(r.preset), "%s", preset.c_str());
  r.n = set.n;
  r.outlier_rate = set.outlier_rate;
  r.threads = threads;
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  std::snprintf(r.isa, sizeof(r.isa), "%s", sp::kernelIsaName());
  r.rss_start_kb = procStatusKb("VmRSS:");
  double t0 = nowMs();
  sp::ModelFile mf = sp::ModelFile::load(model_path);
  r.load_ms = nowMs() - t0;
  sp::ResUNet& net = *mf.network();
  r.params = net.parameterCount();
  auto run = [&](double* map_ms) {
    const sp::SparseTensor x = sp::SparseTensor::withOnes(6, set.coords);
    sp::SparseTensor y = net.infer(x);
    if (map_ms)
      *map_ms = x.manager()->mapSeconds() * 1000.0;
    if (y.size() != set.n)
      throw std::runtime_error("output rows do not match input rows");
    return x;
  };
  t0 = nowMs();
  double first_map_ms = 0;
  sp::SparseTensor first = run(&first_map_ms);
  r.first_ms = nowMs() - t0;
  // Level statistics from the first forward's manager.
  for (int l = 0, s = 1; l < 8 && first.manager()->hasStride(s); ++l, s *= 2) {
    sp::CoordinateManager& m = *first.manager();
    r.points[l] = m.coordinates(s).size();
    r.pairs_block[l] = m.kernelMap(s, s, 3).numPairs();
    if (m.hasStride(2 * s))
      r.pairs_down[l] = m.kernelMap(s, 2 * s, 3).numPairs();
  }
  first = sp::SparseTensor();
  std::vector<double> times, map_times, cpu_times;
  const double start = nowMs();
  // At least 3 repeats, or 1 when a forward takes longer than a second.
  const size_t min_repeats = r.first_ms > 1000.0 ? 1 : 3;
  while (static_cast<int>(times.size()) < o.max_repeats &&
         (nowMs() - start < o.min_seconds * 1000.0 || times.size() < min_repeats)) {
    t0 = nowMs();
    const double c0 = cpuMs();
    double m = 0;
    run(&m);
    times.push_back(nowMs() - t0);
    cpu_times.push_back(cpuMs() - c0);
    map_times.push_back(m);
  }
  r.forward_cpu_ms = median(cpu_times);
  r.map_ms = median(map_times);
  r.repeats = static_cast<int>(times.size());
  r.forward_ms = median(times);
  r.forward_min_ms = *std::min_element(times.begin(), times.end());
  r.rss_peak_kb = procStatusKb("VmHWM:");
  if (train) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    sp::FeatureMatrix grad(set.n, 1);
    for (int i = 0; i < set.n; ++i)
      grad(i, 0) = u(rng) / static_cast<float>(set.n);
    std::vector<double> tt, ot;
    net.zeroGrad();
    // The optimizer (DGR's SGD settings) only for the small networks: on the exact one it would
    // copy the mapped weights and add 1.8 GB of state.
    std::unique_ptr<sp::SGD> sgd;
    if (preset != "exact")
      sgd = std::make_unique<sp::SGD>(net.parameters(), 0.1, 0.8, 1e-4);
    const double tstart = nowMs();
    while (tt.size() < min_repeats || (nowMs() - tstart < o.min_seconds * 1000.0 && tt.size() < 20)) {
      t0 = nowMs();
      const sp::SparseTensor x = sp::SparseTensor::withOnes(6, set.coords);
      net.forward(x, true);
      net.backward(grad);
      tt.push_back(nowMs() - t0);
      if (sgd) {
        t0 = nowMs();
        sgd->step();
        net.zeroGrad();
        ot.push_back(nowMs() - t0);
      }
    }
    r.train_ms = median(tt);
    if (!ot.empty())
      r.optim_ms = median(ot);
    r.rss_train_peak_kb = procStatusKb("VmHWM:");
  }
  return r;
}

// Runs fn in a child process and returns what it wrote into a Result.
template <class Fn>
Result inChild(Fn fn)
{
  int fds[2];
  if (pipe(fds) != 0)
    throw std::runtime_error("pipe failed");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0)
    throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fds[0]);
    Result r;
    try {
      r = fn();
    } catch (const std::exception& e) {
      std::snprintf(r.error, sizeof(r.error), "%s", e.what());
    }
    const ssize_t w = write(fds[1], &r, sizeof(r));
    close(fds[1]);
    _exit(w == static_cast<ssize_t>(sizeof(r)) ? 0 : 1);
  }
  close(fds[1]);
  Result r;
  size_t got = 0;
  while (got < sizeof(r)) {
    const ssize_t k = read(fds[0], reinterpret_cast<char*>(&r) + got, sizeof(r) - got);
    if (k <= 0)
      break;
    got += static_cast<size_t>(k);
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != sizeof(r)) {
    Result e;
    std::snprintf(e.error, sizeof(e.error), "child process died (status %d)", status);
    return e;
  }
  return r;
}

std::string modelPath(const Options& o, const std::string& preset)
{
  return o.tmp_dir + "/pcl_dgr_bench_sparse_" + preset + "_" + std::to_string(getpid()) + ".pdgrnn";
}

sp::ResUNetConfig presetConfig(const std::string& preset)
{
  if (preset == "exact")
    return sp::ResUNetConfig::exactResUNetBN2C(6, 1, 1, 3);
  return preset == "small" ? sp::ResUNetConfig::small(6, 1, 1, 3) : sp::ResUNetConfig::compact(6, 1, 1, 3);
}

} // namespace

int main(int argc, char** argv)
{
  return pcl_dgr_cli::runMain("pcl_dgr_bench_sparse", argc, argv, [&]() -> int {
    const pcl_dgr_cli::Args args(argc, argv, {"help", "no-retain-memory", "stats", "json", "quiet"},
                                 {"data-dir", "scan", "voxel", "sizes", "outlier-rates", "threads", "presets",
                                  "exact-max-size", "train-max-size", "exact-train-max", "min-seconds", "tmp-dir",
                                  "seed", "isa"});
    if (args.has("help")) {
      usage(std::cout);
      return kExitOk;
    }
    Options o;
    try {
      o = parseArgs(args);
    } catch (const std::invalid_argument& e) {
      throw pcl_dgr_cli::UsageError(e.what());
    }
    if (!std::getenv("OMP_WAIT_POLICY")) {
      // On a machine shared with other work, threads spinning at OpenMP barriers while their partner
      // is descheduled made 2-thread forwards up to 70x slower than 1 thread. libgomp reads the policy
      // once at start-up, so restart with it set (OMP_WAIT_POLICY=active in the environment keeps
      // spinning).
      setenv("OMP_WAIT_POLICY", "passive", 1);
      execv("/proc/self/exe", argv);
      std::cerr << "pcl_dgr_bench_sparse: cannot re-execute with OMP_WAIT_POLICY=passive\n";
      return kExitFailure;
    }
    if (o.isa == "generic")
      sp::setKernelIsa(sp::KernelIsa::Generic);
    else if (o.isa == "avx2")
      sp::setKernelIsa(sp::KernelIsa::Avx2Fma);
    if (o.retain_memory)
      sp::retainFreedMemory();
    std::vector<std::string> written;
    auto cleanup = [&]() {
      for (const auto& p : written)
        std::remove(p.c_str());
    };
    try {
      const std::string scan_path = o.data_dir + "/" + o.scan;
      pcl::PointCloud<pcl::PointXYZ> cloud;
      if (access(scan_path.c_str(), R_OK) != 0 || pcl::io::loadPLYFile(scan_path, cloud) != 0 || cloud.empty()) {
        std::cerr << "pcl_dgr_bench_sparse: cannot read scan '" << scan_path << "' (use --data-dir)\n";
        return kExitFailure;
      }
      std::vector<Eigen::Vector3d> scan;
      scan.reserve(cloud.size());
      for (const auto& p : cloud)
        if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
          scan.emplace_back(p.x, p.y, p.z);
      const std::vector<Eigen::Vector3d> scan_vox = voxelise(scan, o.voxel);
      if (!o.quiet)
        std::cerr << "scan: " << scan.size() << " points, " << scan_vox.size() << " voxels at " << o.voxel << " m\n";

      std::vector<CorrespondenceSet> sets;
      for (int n : o.sizes)
        for (double rate : o.outlier_rates)
          sets.push_back(makeSet(scan_vox, scan, n, rate, o.voxel, o.seed));

      std::vector<Result> results;
      for (const std::string& preset : o.presets) {
        const std::string path = modelPath(o, preset);
        Result made = inChild([&]() {
          sp::ResUNet net(presetConfig(preset));
          net.initialize(o.seed);
          sp::ModelMetadata meta;
          meta.architecture = net.config();
          meta.training = {{"note", "random initialisation (benchmark)"}};
          sp::ModelFile::save(path, net, meta);
          Result r;
          r.params = net.parameterCount();
          return r;
        });
        written.push_back(path);
        if (made.error[0]) {
          std::cerr << "pcl_dgr_bench_sparse: creating the " << preset << " model failed: " << made.error << "\n";
          cleanup();
          return kExitFailure;
        }
        if (!o.quiet)
          std::cerr << preset << ": " << made.params << " parameters, model file " << path << "\n";
        for (int threads : o.threads) {
          for (const CorrespondenceSet& set : sets) {
            if (preset == "exact" && set.n > o.exact_max_size)
              continue;
            const bool train = preset == "exact" ? set.n <= o.train_max_size_exact : set.n <= o.train_max_size_compact;
            Result r = inChild([&]() { return measure(o, preset, path, set, threads, train); });
            if (r.error[0]) {
              std::cerr << "pcl_dgr_bench_sparse: " << preset << " N=" << set.n << " threads=" << threads
                        << " failed: " << r.error << "\n";
              cleanup();
              return kExitFailure;
            }
            if (!o.quiet)
              std::cerr << "  " << preset << " N=" << set.n << " outliers=" << set.outlier_rate
                        << " threads=" << threads << ": forward " << r.forward_ms << " ms\n";
            results.push_back(r);
          }
        }
        std::remove(path.c_str());
      }
      written.clear();

      char cpu[256] = "unknown";
      {
        std::ifstream f("/proc/cpuinfo");
        std::string line;
        while (std::getline(f, line))
          if (line.compare(0, 10, "model name") == 0) {
            std::snprintf(cpu, sizeof(cpu), "%s", line.substr(line.find(':') + 2).c_str());
            break;
          }
      }
      if (o.json) {
        const char* policy = std::getenv("OMP_WAIT_POLICY");
        std::printf(
            "{\n  \"cpu\": \"%s\",\n  \"cpus_online\": %ld,\n  \"omp_wait_policy\": \"%s\",\n  \"voxel_size\": %g,\n"
            "  \"results\": [\n",
            cpu, sysconf(_SC_NPROCESSORS_ONLN), policy ? policy : "default", o.voxel);
        for (size_t i = 0; i < results.size(); ++i) {
          const Result& r = results[i];
          std::printf(
              "    {\"preset\": \"%s\", \"parameters\": %lld, \"n\": %d, \"outlier_rate\": %g, \"threads\": %d, "
              "\"isa\": \"%s\", \"load_ms\": %.3f, \"first_forward_ms\": %.3f, \"forward_ms\": %.3f, "
              "\"forward_min_ms\": %.3f, \"forward_cpu_ms\": %.3f, \"kernel_map_ms\": %.3f, \"repeats\": %d, "
              "\"train_step_ms\": %.3f, "
              "\"sgd_step_ms\": %.3f, "
              "\"peak_rss_mb\": %.1f, \"start_rss_mb\": %.1f, \"train_peak_rss_mb\": %.1f, \"points\": [",
              r.preset, static_cast<long long>(r.params), r.n, r.outlier_rate, r.threads, r.isa, r.load_ms, r.first_ms,
              r.forward_ms, r.forward_min_ms, r.forward_cpu_ms, r.map_ms, r.repeats, r.train_ms, r.optim_ms,
              r.rss_peak_kb / 1024.0, r.rss_start_kb / 1024.0, r.rss_train_peak_kb / 1024.0);
          for (int l = 0; l < 8 && r.points[l]; ++l)
            std::printf("%s%lld", l ? ", " : "", static_cast<long long>(r.points[l]));
          std::printf("], \"block_pairs\": [");
          for (int l = 0; l < 8 && r.points[l]; ++l)
            std::printf("%s%lld", l ? ", " : "", static_cast<long long>(r.pairs_block[l]));
          std::printf("]}%s\n", i + 1 < results.size() ? "," : "");
        }
        std::printf("  ]\n}\n");
      } else {
        const char* policy = std::getenv("OMP_WAIT_POLICY");
        std::printf("CPU: %s (%ld online); kernels: %s; OMP_WAIT_POLICY=%s; voxel %.3g m; scan %s\n\n", cpu,
                    sysconf(_SC_NPROCESSORS_ONLN), results.empty() ? "-" : results[0].isa,
                    policy ? policy : "(default)", o.voxel, o.scan.c_str());
        std::printf("| preset | params | N | outliers | threads | load ms | forward ms (median) | forward CPU ms "
                    "| first forward ms | kernel maps ms | train step ms (fwd+bwd) | SGD step ms | peak RSS MB "
                    "| train peak RSS MB |\n");
        std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for (const Result& r : results) {
          char train[32] = "-", trss[32] = "-", optim[32] = "-";
          if (r.optim_ms >= 0)
            std::snprintf(optim, sizeof(optim), "%.1f", r.optim_ms);
          if (r.train_ms >= 0) {
            std::snprintf(train, sizeof(train), "%.1f", r.train_ms);
            std::snprintf(trss, sizeof(trss), "%.0f", r.rss_train_peak_kb / 1024.0);
          }
          std::printf("| %s | %.2fM | %d | %.0f%% | %d | %.1f | %.2f | %.2f | %.2f | %.2f | %s | %s | %.0f | %s |\n",
                      r.preset, r.params / 1e6, r.n, r.outlier_rate * 100, r.threads, r.load_ms, r.forward_ms,
                      r.forward_cpu_ms, r.first_ms, r.map_ms, train, optim, r.rss_peak_kb / 1024.0, trss);
        }
        if (o.stats) {
          std::printf("\nPoints / block kernel-map pairs / strided-map pairs per level (stride 1, 2, 4, 8, ...):\n\n");
          for (const Result& r : results) {
            if (r.threads != o.threads[0])
              continue;
            std::printf("%s N=%d outliers=%.0f%%:", r.preset, r.n, r.outlier_rate * 100);
            for (int l = 0; l < 8 && r.points[l]; ++l)
              std::printf("  s%d: %lld / %lld / %lld", 1 << l, static_cast<long long>(r.points[l]),
                          static_cast<long long>(r.pairs_block[l]), static_cast<long long>(r.pairs_down[l]));
            std::printf("\n");
          }
        }
      }
    } catch (const std::exception& e) {
      std::cerr << "pcl_dgr_bench_sparse: " << e.what() << "\n";
      cleanup();
      return kExitFailure;
    }
    return kExitOk;
  });
}
