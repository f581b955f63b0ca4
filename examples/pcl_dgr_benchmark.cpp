// pcl_dgr_benchmark: recall, errors and time of DGR and its peers on the same inputs.
#include "benchmark/benchmark_data.h"
#include "common/parameter_flags.h"
#include "benchmark/benchmark_from_files.h"
#include "benchmark/benchmark_methods.h"
#include "benchmark/benchmark_report.h"
#include "common/cli.h"

#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/version.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl_dgr_cli;
using namespace pcl_dgr_bench;
namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(Usage: pcl_dgr_benchmark INPUT... [options]

Runs DGR and its peers on the same voxelised clouds and FPFH features and reports recall, TE/RE over
successful pairs, and time per stage. A moved source is moved as read from its file, before
voxelisation and features, as a user's cloud arrives; features are timed separately.

Inputs (at least one, repeatable):
  --pairs FILE         a pair list: 'src tgt' + 16 numbers (4x4, p_tgt = T p_src) or 12 (3x4, KITTI style)
  --3dmatch DIR        3DMatch-style fragments folder (cloud_bin_K.ply) ...
  --gt-log FILE        ... with its gt.log (entry (i, j): source cloud_bin_j, target cloud_bin_i)
  --overlaps FILE      'src tgt overlap' lines (the synthetic generator's overlaps.txt), for recall vs
                       overlap (repeatable)

Options:
  --methods LIST       comma-separated (default: dgr, dgr_no_safeguard, dgr_uniform, dgr_no_icp,
                       pcl_prerejective, pcl_ransac and, with Open3D, o3d_ransac_100k, o3d_ransac_1m,
                       o3d_fgr; --list-methods shows all)
  --model FILE         the 6D inlier network of the DGR variants (default: the shipped model)
  --set K=V[,K=V...]   DGRParameters fields for every DGR variant (e.g. safeguard.ransac.max_hypotheses=200000)
  --preset NAME        indoor (5 cm voxels, 15 deg / 0.3 m success; default) or outdoor (30 cm, 5 deg / 0.6 m)
  --voxel METRES       voxel size (every radius follows it), or 'auto': each pair at the voxel that
                       pcl::DGRRegistration reads off its two files when given none (its point
                       spacing and size; 5 cm near it), and every method at that voxel
  --scale-voxels LIST  run everything at each of these voxel sizes (cost as a function of N)
  --rotations K        add K seeded random rigid motions of each source (ground truth adjusted; default 0)
  --seed S             seed of the motions and of every method (default 0)
  --max-translation M  translation range of the motions (default 5 m)
  --no-unrotated       run only the moved copies
  --solver-only        SOLVER-ONLY: features computed once on the unmoved source and the voxels moved
                       afterwards, so motions test only the solver (not the front end)
  --from-files         FROM FILES: each method runs its whole pipeline from the two files, reading and
                       features included, one problem at a time; dgr_cli runs pcl_dgr_register (start-up
                       included). Methods: dgr_cli, dgr and, with Open3D, o3d_ransac_100k, o3d_fgr
  --re-threshold DEG   success threshold on the rotation error
  --te-threshold M     success threshold on the translation error
  --te-threshold-voxels K  success threshold on the translation error in working voxels of the pair
                       (6: 3DMatch's 0.3 m at 5 cm, for data of any scale)
  --limit N            only the first N problems
  --jobs N             problems run in parallel (results do not change; default 1)
  --threads N          OpenMP threads per method (default: all cores / jobs)
  --out DIR            write results.md, results.csv and the plots there (default: benchmark_out)
  --no-plots           do not call scripts/plot_benchmark.py
  --save-aligned-dir DIR one coloured PLY per problem and method: target grey, source under the estimate red
  --fit-confidence F   fit DGRParameters::confidence.model to the 'dgr' rows (label: success) and
                       write its C++ initialiser to F (run it on pairs the network never saw;
                       scripts/fit_confidence.py fits the out-of-domain model over several runs)
  --json               print the summary as JSON on stdout
  --quiet              no progress bar
  --list-methods       print the method names and exit
  --version            print the version
  -h, --help           this help

Exit status: 0 done, 1 runtime error, 2 usage error.
)";

// The --json summary: one object per method.
std::string summaryJson(const std::vector<MethodSummary>& summaries)
{
  std::ostringstream arr;
  arr << '[';
  for (std::size_t i = 0; i < summaries.size(); ++i) {
    const auto& s = summaries[i];
    JsonObject o;
    o.str("method", s.method).num("problems", s.problems).num("recall", s.recall).num("mean_te_m", s.mean_te_m);
    o.num("mean_re_deg", s.mean_re_deg).num("median_seconds", s.median_seconds).num("mean_seconds", s.mean_seconds);
    o.num("median_total_seconds", s.median_total_seconds);
    JsonObject stages;
    for (const auto& st : s.median_stage_seconds.stages)
      stages.num(st.first, st.second);
    o.raw("median_stage_seconds", stages.dump());
    if (s.classifier.problems > 0) {
      JsonObject c;
      c.num("problems", s.classifier.problems).num("inlier_ratio", s.classifier.inlier_ratio);
      c.num("threshold", s.classifier.threshold).num("precision", s.classifier.precision);
      c.num("recall", s.classifier.recall)
          .num("pooled_auc", s.classifier.pooled_auc)
          .num("mean_auc", s.classifier.mean_auc);
      o.raw("classifier", c.dump());
    }
    arr << (i ? ", " : "") << o.dump();
  }
  arr << ']';
  return arr.str();
}

void saveAligned(const std::string& dir, const ResultRow& row, const Cloud& source, const Cloud& target,
                 const Eigen::Matrix4d& T)
{
  pcl::PointCloud<pcl::PointXYZRGB> out;
  for (const auto& p : target.points) {
    pcl::PointXYZRGB q(p.x, p.y, p.z, 160, 160, 160);
    out.push_back(q);
  }
  Cloud moved;
  pcl::transformPointCloud(source, moved, T.cast<float>());
  for (const auto& p : moved.points) {
    pcl::PointXYZRGB q(p.x, p.y, p.z, 230, 40, 40);
    out.push_back(q);
  }
  std::string name = row.pair + "_r" + std::to_string(row.rotation) + "_" + row.method + (row.success ? "" : "_FAIL");
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
      c = '_';
  pcl_dgr::io::savePointCloud((fs::path(dir) / (name + ".ply")).string(), out);
}

// scripts/plot_benchmark.py on OUT/results.csv; a missing matplotlib costs the plots, not the run.
void plotResults(const std::string& out_dir, const SuccessCriteria& criteria)
{
  const fs::path script = fs::path(PCL_DGR_SOURCE_DIR) / "scripts" / "plot_benchmark.py";
  const std::string cmd = std::string("'") + PCL_DGR_PYTHON + "' '" + script.string() + "' '" +
                          (fs::path(out_dir) / "results.csv").string() + "' --out '" + out_dir + "' --re-threshold " +
                          std::to_string(criteria.max_rotation_deg) + " --te-threshold " +
                          std::to_string(criteria.max_translation_m);
  if (std::system(cmd.c_str()) != 0)
    std::cerr << "pcl_dgr_benchmark: plotting failed (is python3-matplotlib installed?); the CSV is in " << out_dir
              << "\n";
}

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_benchmark", argc, argv, [&]() -> int {
    const Args args(argc, argv,
                    {"help", "json", "quiet", "no-unrotated", "no-plots", "list-methods", "solver-only", "from-files"},
                    {"pairs",
                     "3dmatch",
                     "gt-log",
                     "overlaps",
                     "methods",
                     "preset",
                     "voxel",
                     "scale-voxels",
                     "rotations",
                     "seed",
                     "max-translation",
                     "re-threshold",
                     "te-threshold",
                     "te-threshold-voxels",
                     "limit",
                     "jobs",
                     "threads",
                     "out",
                     "save-aligned-dir",
                     "model",
                     "set",
                     "fit-confidence"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (args.has("list-methods")) {
      for (const auto& n : methodNames())
        std::cout << n << (n.rfind("o3d_", 0) == 0 && !open3dAvailable() ? " (unavailable: no Open3D)" : "") << "\n";
      return kOk;
    }
    if (!args.positional().empty())
      throw UsageError("unexpected argument '" + args.positional().front() + "'");

    // Inputs.
    std::vector<pcl_dgr::io::RegistrationPair> pairs;
    for (const auto& f : allValues(argc, argv, "pairs")) {
      const auto p = pcl_dgr::io::readPairList(f);
      pairs.insert(pairs.end(), p.begin(), p.end());
    }
    const auto dirs = allValues(argc, argv, "3dmatch"), logs = allValues(argc, argv, "gt-log");
    if (dirs.size() != logs.size())
      throw UsageError("every --3dmatch DIR needs its --gt-log FILE");
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const auto p = pcl_dgr::io::read3DMatchBenchmark(dirs[i], logs[i], true);
      pairs.insert(pairs.end(), p.begin(), p.end());
    }
    if (pairs.empty())
      throw UsageError("no pairs: give --pairs FILE or --3dmatch DIR --gt-log FILE");

    const std::string preset = args.get("preset", "indoor");
    if (preset != "indoor" && preset != "outdoor")
      throw UsageError("--preset must be 'indoor' or 'outdoor'");
    SuccessCriteria criteria;
    if (preset == "outdoor")
      criteria = {5.0, 0.6};
    criteria.max_rotation_deg = args.getDouble("re-threshold", criteria.max_rotation_deg);
    criteria.max_translation_m = args.getDouble("te-threshold", criteria.max_translation_m);
    criteria.max_translation_voxels = args.getDouble("te-threshold-voxels", 0.0);
    if (criteria.max_translation_voxels < 0.0)
      throw UsageError("--te-threshold-voxels must be >= 0");
    // --voxel auto: one group (voxel 0 stands for it); each problem carries its own voxel.
    const bool auto_voxel = args.get("voxel") == "auto";
    if (auto_voxel && args.has("scale-voxels"))
      throw UsageError("--voxel auto and --scale-voxels exclude each other");
    std::vector<double> voxels;
    if (auto_voxel) {
      voxels.push_back(0.0);
    } else if (args.has("scale-voxels")) {
      for (const auto& v : splitList(args.get("scale-voxels"), ','))
        voxels.push_back(std::stod(v));
    } else {
      voxels.push_back(args.getDouble("voxel", preset == "outdoor" ? 0.30 : 0.05));
    }
    for (double v : voxels)
      if (!(v > 0.0) && !auto_voxel)
        throw UsageError("voxel sizes must be positive (or --voxel auto)");

    const int rotations = static_cast<int>(args.getInt("rotations", 0));
    const std::uint64_t seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    if (rotations < 0)
      throw UsageError("--rotations must be >= 0");
    std::vector<Problem> problems =
        makeProblems(pairs, rotations, seed, args.getDouble("max-translation", 5.0), !args.has("no-unrotated"));
    for (const auto& file : allValues(argc, argv, "overlaps")) {
      const auto overlaps = readOverlaps(file);
      for (auto& p : problems) {
        const auto it = overlaps.find({p.source_path, p.target_path});
        if (it != overlaps.end())
          p.overlap = it->second;
      }
    }
    const long long limit = args.getInt("limit", 0);
    if (limit > 0 && static_cast<std::size_t>(limit) < problems.size())
      problems.resize(static_cast<std::size_t>(limit));

    const ParameterOverrides overrides = pcl_dgr_cli::parameterAssignments(args.get("set"));

    // The voxel DGRRegistration would choose for each pair when given none (on the files as read;
    // the scale of a cloud does not change under a rigid motion), with --set's automatic_voxels_across
    // and max_voxel_ratio as the DGR methods will see them.
    std::map<std::pair<std::string, std::string>, double> pair_voxel;
    if (auto_voxel) {
      pcl_dgr::frontend::FrontEndOptions scale_only;
      CloudCache scales(scale_only, 1);
      pcl_dgr::DGRParameters automatic = pcl_dgr::DGRParameters::automatic();
      for (const auto& kv : overrides)
        pcl_dgr_cli::setParameter(automatic, kv.first, kv.second);
      pcl_dgr::frontend::VoxelChoice choice;
      choice.voxels_across = automatic.front_end.automatic_voxels_across;
      choice.preferred_voxel = pcl_dgr::defaultWeighting()->trainedVoxelSize();
      choice.snap_ratio = automatic.front_end.max_voxel_ratio;
      for (auto& p : problems) {
        auto [it, fresh] = pair_voxel.try_emplace({p.source_path, p.target_path}, 0.0);
        if (fresh)
          it->second =
              pcl_dgr::frontend::chooseVoxelSize(scales.scale(p.source_path), scales.scale(p.target_path), choice);
        if (!(it->second > 0.0))
          throw std::runtime_error("no voxel size can be read off " + p.source_path + " and " + p.target_path);
        p.voxel_size = it->second;
      }
    }

    const bool from_files = args.has("from-files");
    const std::vector<std::string> method_names = args.has("methods")
                                                      ? splitList(args.get("methods"), ',')
                                                      : (from_files ? fromFilesMethodNames() : defaultMethodNames());
    if (from_files) {
      if (voxels.size() != 1)
        throw UsageError("--from-files runs at one voxel size");
      FromFilesOptions fo;
      fo.register_tool = (fs::path(argv[0]).parent_path() / "pcl_dgr_register").string();
      const std::string out_dir = args.get("out", "benchmark_out");
      fo.scratch_dir = (fs::path(out_dir) / "moved_sources").string();
      fo.threads = static_cast<int>(args.getInt("threads", std::max(1u, std::thread::hardware_concurrency())));
      fo.voxel_size = voxels.front(); // 0: each problem's own, and pcl_dgr_register is given none
      fo.seed = seed;
      fo.preset = preset;
      fo.criteria = criteria;
      fs::create_directories(out_dir);
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
      ProgressBar bar(problems.size() * method_names.size(), "from files", !args.has("quiet"));
      std::size_t done = 0;
      const std::vector<ResultRow> rows =
          runFromFiles(problems, method_names, fo, [&](const std::string& m) { bar.update(++done, m); });
      bar.finish();
      fs::remove_all(fo.scratch_dir);
      std::ostringstream header;
      header
          << "pcl_dgr " << pcl_dgr::version() << " benchmark FROM FILES: " << problems.size() << " problems ("
          << pairs.size() << " pairs, " << rotations << " seeded rigid motions each written to a file first, seed "
          << seed << ") at voxel size "
          << (auto_voxel ? std::string("read off each pair's files") : std::to_string(fo.voxel_size) + " m") << ", on "
          << machineDescription() << ", " << fo.threads
          << " thread(s), one problem at a time. Times are wall times of the whole pipeline from the two files "
             "(reading, voxels, features, registration; dgr_cli: the pcl_dgr_register process, start-up included).\n\n";
      std::ostringstream md;
      std::vector<std::string> from_files_settings;
      for (const auto& m : method_names)
        from_files_settings.push_back(fromFilesMethodSettings(m));
      const std::vector<MethodSummary> summaries = summarise(rows, method_names, from_files_settings);
      writeMarkdown(md, summaries, criteria, header.str());
      std::ofstream(fs::path(out_dir) / "results.md") << md.str();
      {
        std::ofstream csv(fs::path(out_dir) / "results.csv");
        writeCsv(csv, rows);
      }
      if (!args.has("no-plots"))
        plotResults(out_dir, criteria);
      if (args.has("json"))
        std::cout << summaryJson(summaries) << "\n";
      else
        std::cout << md.str() << "Wrote " << (fs::path(out_dir) / "results.md").string() << " and results.csv\n";
      return kOk;
    }
    std::vector<std::unique_ptr<Method>> methods;
    std::vector<std::string> settings;
    for (const auto& n : method_names) {
      try {
        methods.push_back(makeMethod(n, args.get("model"), overrides, preset));
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
      settings.push_back(methods.back()->settings());
    }

    const int jobs = static_cast<int>(std::max<long long>(1, args.getInt("jobs", 1)));
    const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = static_cast<int>(args.getInt("threads", std::max(1, hw / jobs)));
    const std::string out_dir = args.get("out", "benchmark_out");
    fs::create_directories(out_dir);
    const std::string aligned_dir = args.get("save-aligned-dir");
    if (!aligned_dir.empty())
      fs::create_directories(aligned_dir);
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);

    // Work items: (voxel, problem); each runs every method in order.
    struct Item {
      double voxel;
      std::size_t problem;
    };
    std::vector<Item> items;
    for (double v : voxels)
      for (std::size_t p = 0; p < problems.size(); ++p)
        items.push_back({v, p});
    std::vector<std::vector<ResultRow>> results(items.size());
    const bool solver_only = args.has("solver-only");
    std::map<double, std::unique_ptr<CloudCache>> caches;
    std::mutex cache_mutex;
    auto cacheFor = [&](double v) -> CloudCache& {
      std::lock_guard<std::mutex> lock(cache_mutex);
      std::unique_ptr<CloudCache>& c = caches[v];
      if (!c) {
        pcl_dgr::DGRParameters front = pcl_dgr::DGRParameters::forVoxelSize(v);
        for (const auto& kv : overrides)
          pcl_dgr_cli::setParameter(front, kv.first, kv.second);
        front.voxel_size = v;
        c = std::make_unique<CloudCache>(front.frontEndOptions(), threads);
      }
      return *c;
    };
    std::mutex global_random_mutex, progress_mutex, error_mutex;
    std::atomic<std::size_t> next{0}, done{0};
    std::string first_error;
    ProgressBar bar(items.size() * methods.size(), "benchmark", !args.has("quiet"));
    auto worker = [&]() {
#ifdef _OPENMP
      omp_set_num_threads(threads);
#endif
      for (std::size_t i = next++; i < items.size(); i = next++) {
        try {
          const Problem& pr = problems[items[i].problem];
          const double voxel = auto_voxel ? pr.voxel_size : items[i].voxel;
          CloudCache& cache = cacheFor(voxel);
          // By default the motion is applied to the file's points, before voxels and features.
          const auto src = solver_only ? cache.get(pr.source_path) : cache.get(pr.source_path, pr.motion);
          const auto tgt = cache.get(pr.target_path);
          Cloud::ConstPtr moved = src->voxels;
          if (solver_only) {
            auto m = pcl::make_shared<Cloud>();
            pcl::transformPointCloud(*src->voxels, *m, pr.motion.cast<float>());
            moved = m;
          }
          const MethodInput in{*src, *tgt, moved, pr, voxel, seed};
          for (const auto& m : methods) {
            MethodOutput o;
            if (m->usesGlobalRandomState()) {
              std::lock_guard<std::mutex> lock(global_random_mutex);
              o = m->run(in);
            } else {
              o = m->run(in);
            }
            ResultRow row;
            row.pair = pr.pair_name;
            row.rotation = pr.rotation;
            row.overlap = pr.overlap;
            row.voxel_size = voxel;
            row.method = m->name();
            row.converged = o.converged;
            row.path = o.path;
            row.unguided = o.unguided;
            row.voxels_across = o.voxels_across;
            row.correspondences = o.correspondences;
            row.gt_inliers = o.gt_inliers;
            row.pose_inliers = o.pose_inliers;
            // Errors of the pose from the source's file frame (estimate after the motion), so that
            // TE keeps the 3DMatch meaning and compares across motions: a translation of the
            // source would otherwise lengthen the lever arm of every rotation error.
            const Eigen::Matrix4d estimate = o.transform * pr.motion;
            const Eigen::Matrix4d truth = pr.ground_truth * pr.motion;
            const pcl_dgr::evaluation::PoseError error = pcl_dgr::evaluation::poseError(estimate, truth);
            row.re_deg = error.rotation_deg;
            row.te_m = error.translation;
            row.success = criteria.success(row.re_deg, row.te_m, voxel);
            row.seconds = o.seconds;
            row.feature_seconds = src->feature_seconds + tgt->feature_seconds;
            row.source_points = src->voxels->size();
            row.target_points = tgt->voxels->size();
            row.timings = o.timings;
            row.scores = std::move(o.scores);
            row.labels = std::move(o.labels);
            row.confidence = o.confidence;
            row.confidence_features = o.confidence_features;
            if (!aligned_dir.empty())
              saveAligned(aligned_dir, row, *moved, *tgt->voxels, o.transform);
            results[i].push_back(row);
            std::lock_guard<std::mutex> lock(progress_mutex);
            bar.update(++done, m->name());
          }
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (first_error.empty())
            first_error = e.what();
          next = items.size();
        }
      }
    };
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs; ++j)
      pool.emplace_back(worker);
    for (auto& t : pool)
      t.join();
    bar.finish();
    if (!first_error.empty())
      throw std::runtime_error(first_error);

    std::vector<ResultRow> rows;
    for (const auto& r : results)
      rows.insert(rows.end(), r.begin(), r.end());

    std::ostringstream header;
    header << "pcl_dgr " << pcl_dgr::version() << " benchmark: " << problems.size() << " problems (" << pairs.size()
           << " pairs, " << rotations << " seeded rigid motions each, seed " << seed << ", "
           << (solver_only ? "SOLVER-ONLY: features of the unmoved source, voxels moved afterwards"
                           : "each motion applied to the source before voxelisation and features")
           << ") at voxel size";
    if (auto_voxel)
      header << " read off each pair's files (what pcl::DGRRegistration chooses when given none)";
    else
      for (double v : voxels)
        header << ' ' << v;
    header << (auto_voxel ? "" : " m") << ", on " << machineDescription() << ", " << jobs << " job(s) x " << threads
           << " thread(s).\n\n";
    std::ostringstream md;
    for (double v : voxels) {
      std::vector<ResultRow> at;
      for (const auto& r : rows)
        if (auto_voxel || r.voxel_size == v)
          at.push_back(r);
      const auto summaries = summarise(at, method_names, settings);
      std::ostringstream h;
      if (voxels.size() > 1)
        h << "### voxel " << v << " m\n\n";
      writeMarkdown(md, summaries, criteria, v == voxels.front() ? header.str() + h.str() : h.str());
      md << "\n";
    }
    {
      std::ofstream f(fs::path(out_dir) / "results.md");
      f << md.str();
      std::ofstream c(fs::path(out_dir) / "results.csv");
      writeCsv(c, rows);
    }
    if (args.has("fit-confidence")) {
      const std::string method = std::find(method_names.begin(), method_names.end(), "dgr") != method_names.end()
                                     ? "dgr"
                                     : method_names.front();
      std::ofstream f(args.get("fit-confidence"));
      std::ostringstream fit;
      fitConfidence(rows, method, fit);
      f << fit.str();
      std::cerr << fit.str();
      if (!f)
        throw std::runtime_error("cannot write '" + args.get("fit-confidence") + "'");
    }
    if (!args.has("no-plots"))
      plotResults(out_dir, criteria);

    if (args.has("json")) {
      std::cout << summaryJson(summarise(rows, method_names, settings)) << "\n";
    } else {
      std::cout << md.str() << "Wrote " << (fs::path(out_dir) / "results.md").string() << " and results.csv\n";
    }
    return kOk;
  });
}
