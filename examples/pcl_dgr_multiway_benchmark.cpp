// pcl_dgr_multiway_benchmark: multi-way registration against ground truth, for pcl_dgr (robust
// pose graph), the same graph solved by plain least squares, and Open3D's reconstruction recipe.
#include "benchmark/multiway_open3d.h"
#include "common/cli.h"
#include "common/multiway_support.h"
#include "common/parameter_flags.h"

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/multiway/dgr_multiway_registration.h>
#include <pcl_dgr/evaluation/trajectory_error.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

using namespace pcl_dgr_cli;
namespace fs = std::filesystem;

namespace {

const char* kUsage = R"(Usage: pcl_dgr_multiway_benchmark (--scene DIR)... [--redkitchen] [--7scenes] [options]

Runs multi-way registration on scenes with ground truth and reports, per scene and method, the
absolute trajectory error (ATE, RMSE of the fragment positions after a rigid alignment), the
relative pose error of every ground-truth pair (success: RE < 15 deg and TE < 0.3 m, or the KITTI
rule), the registered edges against the truth (right, wrong, wrong ones kept by the optimiser),
and the time (reading included).

Scenes:
  --scene DIR         DIR/fragments.txt (fragment files in order), DIR/trajectory.log (true poses,
                      p_0 = T_k p_k), optionally DIR/gt.log (pairs, T maps j into i) and
                      DIR/odometry.log (k, k+1 entries), as written by pcl_dgr_synth --sequence
                      and --streets --sequence; repeatable
  --redkitchen        the five real redkitchen fragments of the data folder, with the 3DMatch and
                      3DLoMatch gt.log pairs (the truth trajectory is their (0, k) entries)
  --7scenes           five real Kinect frames of 7-Scenes redkitchen (2-25 cm apart) with their
                      poses (pairs.txt)
  --data DIR          the data folder (default: the build's PCL_DGR_DATA_DIR)

Options:
  --methods LIST      comma-separated: dgr_multiway, dgr_multiway_gnc (graduated non-convexity),
                      dgr_multiway_sequence (neighbours in input order as certain edges),
                      dgr_least_squares (no robust kernel), o3d_multiway, odometry (the
                      odometry.log chained, no loop closure; needs --odometry) (default: all but
                      dgr_multiway_sequence and odometry; the dgr_* methods share one set of
                      registrations)
  --preset NAME       pairwise parameters: indoor (default) or outdoor (LiDAR streets, 0.3 m)
  --voxel METRES      voxel size (default: the preset's, 0.05 indoors)
  --set K=V[,K=V...]  pairwise DGRParameters fields (e.g. safeguard.second_opinion.alternatives=0)
  --odometry          each scene's odometry.log enters the graph as certain edges
                      (addOdometryEdge), as a LiDAR or wheel odometry does in a mapping back end;
                      those pairs are not registered
  --refine-odometry   with --odometry: the odometry pairs are registered too and enter the graph
                      beside the odometry, which keeps a tenth of its weight
  --success RULE      3dmatch (RE < 15 deg, TE < 0.3 m; default) or kitti (5 deg, 0.6 m): the rule
                      of the gt pairs and of the registered edges
  --all-pairs-up-to N, --window N, --loop-candidates N
                      pcl_dgr's pair policy (defaults 40, 3, 6: all pairs up to 40 fragments);
                      the Open3D peer always registers every pair, as its recipe does
  --o3d-iterations N  RANSAC iterations of the Open3D peer (default 100000)
  --seed N            seed (default 0)
  --threads N         OpenMP threads (default: all)
  --out DIR           write results.csv, summary.md and the estimated trajectories there
  --json              print the results as one JSON object
  --quiet             no progress output
  --version           print the version
  -h, --help          this help

Exit status: 0 done, 1 runtime error, 2 usage error.
)";

struct Scene {
  std::string name;
  std::vector<std::string> files;
  std::vector<Eigen::Matrix4d> truth;
  std::vector<pcl_dgr::io::GtLogEntry> gt_pairs;
  std::vector<pcl_dgr::io::GtLogEntry> odometry; ///< (k, k+1) entries of odometry.log, when given
};

Scene readScene(const std::string& dir)
{
  Scene s;
  s.name = fs::path(dir).filename().string();
  if (s.name.empty())
    s.name = fs::path(dir).parent_path().filename().string();
  s.files = readFragmentList((fs::path(dir) / "fragments.txt").string());
  for (const auto& e : pcl_dgr::io::readGtLog((fs::path(dir) / "trajectory.log").string()))
    s.truth.push_back(e.transform);
  if (s.truth.size() != s.files.size())
    throw std::runtime_error(dir + ": " + std::to_string(s.truth.size()) + " true poses for " +
                             std::to_string(s.files.size()) + " fragments");
  if (fs::exists(fs::path(dir) / "gt.log"))
    s.gt_pairs = pcl_dgr::io::readGtLog((fs::path(dir) / "gt.log").string());
  if (fs::exists(fs::path(dir) / "odometry.log"))
    s.odometry = pcl_dgr::io::readGtLog((fs::path(dir) / "odometry.log").string());
  return s;
}

Scene redkitchen(const std::string& data)
{
  Scene s;
  s.name = "redkitchen_real";
  const fs::path d = fs::path(data) / "3dmatch";
  for (const char* f :
       {"fragments/7-scenes-redkitchen/cloud_bin_0.ply", "fragments/7-scenes-redkitchen/cloud_bin_1.ply",
        "fragments/7-scenes-redkitchen/cloud_bin_4.ply", "fragments_voxel0.025/7-scenes-redkitchen/cloud_bin_5.ply",
        "fragments_voxel0.025/7-scenes-redkitchen/cloud_bin_6.ply"})
    s.files.push_back((d / f).string());
  const std::vector<int> ids = gtLogIds(s.files);
  for (const char* log :
       {"benchmarks/3DMatch/7-scenes-redkitchen/gt.log", "benchmarks/3DLoMatch/7-scenes-redkitchen/gt.log"})
    for (const auto& e : pcl_dgr::io::readGtLog((d / log).string()))
      if (std::count(ids.begin(), ids.end(), e.i) && std::count(ids.begin(), ids.end(), e.j))
        s.gt_pairs.push_back(e);
  s.truth.assign(s.files.size(), Eigen::Matrix4d::Identity());
  std::vector<char> have(s.files.size(), 0);
  have[0] = 1;
  for (const auto& e : s.gt_pairs)
    if (e.i == ids[0])
      for (std::size_t k = 1; k < ids.size(); ++k)
        if (ids[k] == e.j) {
          s.truth[k] = e.transform;
          have[k] = 1;
        }
  if (std::count(have.begin(), have.end(), 1) != static_cast<long>(have.size()))
    throw std::runtime_error("redkitchen: the gt.log files do not give every fragment's pose relative to cloud_bin_0");
  return s;
}

// Five real Kinect frames of 7-Scenes redkitchen (single depth images, 2-25 cm apart), with the
// poses of their pairs.txt.
Scene sevenScenes(const std::string& data)
{
  Scene s;
  s.name = "7scenes_frames_real";
  const fs::path d = fs::path(data) / "7scenes_redkitchen_rgbd";
  const std::vector<pcl_dgr::io::RegistrationPair> pairs = pcl_dgr::io::readPairList((d / "pairs.txt").string());
  for (const char* f : {"frame-000008", "frame-000020", "frame-000032", "frame-000044", "frame-000057"})
    s.files.push_back((d / "clouds" / (std::string(f) + ".ply")).string());
  auto index = [&](const std::string& path) {
    for (std::size_t k = 0; k < s.files.size(); ++k)
      if (fs::equivalent(path, s.files[k]))
        return static_cast<int>(k);
    throw std::runtime_error("7-Scenes pairs.txt names an unknown cloud '" + path + "'");
  };
  s.truth.assign(s.files.size(), Eigen::Matrix4d::Identity());
  for (const auto& p : pairs) {
    const int src = index(p.source_path), tgt = index(p.target_path);
    s.gt_pairs.push_back({tgt, src, 0, p.ground_truth}); // T maps src into tgt
    if (tgt == 0)
      s.truth[static_cast<std::size_t>(src)] = p.ground_truth;
  }
  return s;
}

// dgr_multiway: the defaults; _gnc: graduated non-convexity; _sequence: neighbours in input order
// as certain edges; dgr_least_squares: no robust kernel. All share one set of registrations.
const std::vector<std::string> kDgrMethods = {"dgr_multiway", "dgr_multiway_gnc", "dgr_multiway_sequence",
                                              "dgr_least_squares"};

struct Row {
  std::string scene, method;
  int fragments = 0, placed = 0;
  double ate_rmse = NAN, ate_max = NAN;
  int gt_pairs = 0, gt_success = 0;
  double median_re = NAN, median_te = NAN;
  int pairs_registered = 0, edges = 0, pruned = 0;
  /// Registered pairs whose pose is right / wrong by the rule, and the wrong ones the optimiser kept.
  int registered_right = 0, registered_wrong = 0, kept_wrong = 0;
  double seconds = 0;
};

double median(std::vector<double> v)
{
  if (v.empty())
    return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

void score(Row& row, const Scene& scene, const std::vector<Eigen::Matrix4d>& poses, const std::vector<char>& placed,
           const pcl_dgr::evaluation::SuccessRule& rule)
{
  row.fragments = static_cast<int>(scene.files.size());
  row.placed = static_cast<int>(std::count(placed.begin(), placed.end(), 1));
  if (row.placed > 0) {
    const auto ate = pcl_dgr::evaluation::absoluteTrajectoryError(poses, scene.truth, placed);
    row.ate_rmse = ate.rmse;
    row.ate_max = ate.max;
  }
  std::vector<double> re, te;
  for (const PairError& p : relativeErrors(scene.files, poses, placed, scene.gt_pairs)) {
    ++row.gt_pairs;
    row.gt_success += p.success(rule) ? 1 : 0;
    re.push_back(p.placed ? p.rotation_error_deg : 180.0);
    te.push_back(p.placed ? p.translation_error_m : 1e3);
  }
  row.median_re = median(re);
  row.median_te = median(te);
}

/// Each registered edge against the true relative pose of its pair.
void scoreEdges(Row& row, const Scene& scene, const std::vector<pcl::registration::MultiwayEdge>& edges,
                const pcl_dgr::evaluation::SuccessRule& rule)
{
  for (const auto& e : edges) {
    if (!e.registered)
      continue;
    const Eigen::Matrix4d truth =
        scene.truth[static_cast<std::size_t>(e.i)].inverse() * scene.truth[static_cast<std::size_t>(e.j)];
    const auto [re, te] = pcl_dgr::evaluation::poseError(e.transformation, truth);
    const bool right = e.transformation.allFinite() && rule.accepts({re, te});
    (right ? row.registered_right : row.registered_wrong) += 1;
    row.kept_wrong += !right && e.kept ? 1 : 0;
  }
}

/// Per edge: what the registration and the optimiser did, its error against the truth, and
/// whether the pair is a ground-truth pair (gt.log), to tell loop candidates that overlap.
void writeEdges(const std::string& path, const Scene& scene, const std::vector<pcl::registration::MultiwayEdge>& edges)
{
  std::ofstream csv(path);
  csv << "i,j,odometry,registered,converged,confidence,in_graph,kept,line_process,re_deg,te_m,gt_pair,seconds\n"
      << std::setprecision(6);
  for (const auto& e : edges) {
    const Eigen::Matrix4d truth =
        scene.truth[static_cast<std::size_t>(e.i)].inverse() * scene.truth[static_cast<std::size_t>(e.j)];
    const auto [re, te] = pcl_dgr::evaluation::poseError(e.transformation, truth);
    const bool gt_pair = std::any_of(scene.gt_pairs.begin(), scene.gt_pairs.end(), [&](const auto& g) {
      return (g.i == e.i && g.j == e.j) || (g.i == e.j && g.j == e.i);
    });
    csv << e.i << "," << e.j << "," << e.odometry << "," << e.registered << "," << e.converged << "," << e.confidence
        << "," << e.in_graph << "," << e.kept << "," << e.line_process << "," << re << "," << te << "," << gt_pair
        << "," << e.seconds << "\n";
  }
  if (!csv)
    throw std::runtime_error("cannot write '" + path + "'");
}

/// The odometry alone: p_0 = P_k p_k with P_{k+1} = P_k O_k.
std::vector<Eigen::Matrix4d> chainOdometry(const Scene& scene)
{
  std::vector<Eigen::Matrix4d> poses(scene.files.size(), Eigen::Matrix4d::Identity());
  for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
    const auto step = std::find_if(scene.odometry.begin(), scene.odometry.end(), [&](const auto& e) {
      return e.i == static_cast<int>(k) && e.j == static_cast<int>(k + 1);
    });
    if (step == scene.odometry.end())
      throw std::runtime_error(scene.name + ": odometry.log has no entry (" + std::to_string(k) + ", " +
                               std::to_string(k + 1) + ")");
    poses[k + 1] = poses[k] * step->transform;
  }
  return poses;
}

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_multiway_benchmark", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help", "redkitchen", "7scenes", "json", "quiet", "odometry", "refine-odometry"},
                    {"scene", "data", "methods", "voxel", "o3d-iterations", "seed", "threads", "out", "all-pairs-up-to",
                     "window", "loop-candidates", "preset", "success", "odometry-candidates", "set"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (!args.positional().empty())
      throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    const std::vector<std::string> scene_dirs = allValues(argc, argv, "scene");
    if (scene_dirs.empty() && !args.has("redkitchen") && !args.has("7scenes"))
      throw UsageError("give at least one --scene DIR, --redkitchen or --7scenes");
    const std::string default_methods = std::string("dgr_multiway,dgr_multiway_gnc,dgr_least_squares") +
                                        (pcl_dgr_bench::open3dMultiwayAvailable() ? ",o3d_multiway" : "");
    const std::vector<std::string> methods = splitList(args.get("methods", default_methods));
    for (const std::string& m : methods) {
      if (!std::count(kDgrMethods.begin(), kDgrMethods.end(), m) && m != "o3d_multiway" && m != "odometry")
        throw UsageError("unknown method '" + m + "'");
      if (m == "odometry" && !args.has("odometry"))
        throw UsageError("the odometry method needs --odometry");
      if (m == "o3d_multiway" && !pcl_dgr_bench::open3dMultiwayAvailable())
        throw UsageError("o3d_multiway needs a build with Open3D (apt-get install libopen3d-dev)");
    }
    pcl_dgr::DGRParameters pairwise;
    try {
      pairwise = pcl::registration::DGRMultiwayParameters::pairwiseFrom(
          pcl_dgr::DGRParameters::preset(args.get("preset", "indoor")));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--preset: ") + e.what());
    }
    if (pairwise.voxel_size <= 0)
      throw UsageError("--preset: multi-way needs a preset with a fixed voxel (indoor or outdoor)");
    pcl_dgr_cli::setParameters(pairwise, args.get("set"));
    const double voxel = args.getDouble("voxel", pairwise.voxel_size);
    pairwise.voxel_size = voxel;
    const std::string success = args.get("success", "3dmatch");
    if (success != "3dmatch" && success != "kitti")
      throw UsageError("--success: expected 3dmatch or kitti, got '" + success + "'");
    const pcl_dgr::evaluation::SuccessRule rule = success == "kitti" ? pcl_dgr::evaluation::SuccessRule::kitti()
                                                                     : pcl_dgr::evaluation::SuccessRule::threeDMatch();
    const bool use_odometry = args.has("odometry");
    if (args.has("refine-odometry") && !use_odometry)
      throw UsageError("--refine-odometry needs --odometry");
    const int o3d_iterations = static_cast<int>(args.getInt("o3d-iterations", 100000));
    const std::uint64_t seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    const int threads = static_cast<int>(args.getInt("threads", 0));
    if (!(voxel > 0) || o3d_iterations < 1 || threads < 0)
      throw UsageError("--voxel and --o3d-iterations must be positive, --threads >= 0");
    const bool quiet = args.has("quiet") || args.has("json");
    pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

    std::vector<Scene> scenes;
    for (const std::string& d : scene_dirs)
      scenes.push_back(readScene(d));
    if (args.has("redkitchen"))
      scenes.push_back(redkitchen(args.get("data", PCL_DGR_DATA_DIR)));
    if (args.has("7scenes"))
      scenes.push_back(sevenScenes(args.get("data", PCL_DGR_DATA_DIR)));
    const std::string out_dir = args.get("out", "");
    if (!out_dir.empty())
      fs::create_directories(out_dir);

    if (use_odometry)
      for (const Scene& scene : scenes)
        if (scene.odometry.empty())
          throw UsageError("--odometry: scene '" + scene.name + "' has no odometry.log");

    std::vector<Row> rows;
    for (const Scene& scene : scenes) {
      if (std::count(methods.begin(), methods.end(), "odometry")) {
        const auto start = std::chrono::steady_clock::now();
        Row row;
        row.scene = scene.name;
        row.method = "odometry";
        const std::vector<Eigen::Matrix4d> poses = chainOdometry(scene);
        const std::vector<char> placed(poses.size(), 1);
        score(row, scene, poses, placed, rule);
        row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        rows.push_back(row);
        if (!out_dir.empty())
          writeTrajectory((fs::path(out_dir) / (scene.name + "_odometry.log")).string(), poses, placed);
      }
      bool want_dgr = false;
      for (const std::string& m : kDgrMethods)
        want_dgr = want_dgr || std::count(methods.begin(), methods.end(), m);
      if (want_dgr) {
        const auto start = std::chrono::steady_clock::now();
        pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ> multiway;
        pcl::registration::DGRMultiwayParameters params;
        params.pairwise = pairwise;
        params.pairwise.seed = seed;
        params.pairwise.threads = threads;
        params.pairs.all_pairs_up_to = static_cast<int>(args.getInt("all-pairs-up-to", params.pairs.all_pairs_up_to));
        params.pairs.sequence_window = static_cast<int>(args.getInt("window", params.pairs.sequence_window));
        params.pairs.loop_candidates = static_cast<int>(args.getInt("loop-candidates", params.pairs.loop_candidates));
        params.odometry_refinement.enabled = args.has("refine-odometry");
        params.pairs.odometry_candidates =
            static_cast<int>(args.getInt("odometry-candidates", params.pairs.odometry_candidates));
        multiway.setParameters(params);
        for (const std::string& f : scene.files)
          multiway.addPointCloud(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(f));
        if (use_odometry)
          for (const auto& e : scene.odometry)
            multiway.addOdometryEdge(e.i, e.j, e.transform);
        std::unique_ptr<ProgressBar> bar;
        multiway.setProgressCallback([&](std::size_t done, std::size_t total) {
          if (!bar)
            bar = std::make_unique<ProgressBar>(total, scene.name + " dgr pairs", !quiet);
          bar->update(done);
        });
        multiway.compute();
        if (bar)
          bar->finish();
        const double robust_optimisation = multiway.getResult().graph.seconds;
        const double seconds_robust = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (multiway.getPoses().empty())
          throw std::runtime_error(scene.name + ": " + multiway.getResult().message);
        for (const std::string& method : kDgrMethods) {
          if (!std::count(methods.begin(), methods.end(), method))
            continue;
          Row row;
          row.scene = scene.name;
          row.method = method;
          double seconds = seconds_robust;
          if (method != "dgr_multiway") {
            // The same registrations and graph; only the optimisation differs.
            pcl::registration::DGRMultiwayParameters variant = params;
            variant.graph.robust = method != "dgr_least_squares";
            variant.graph.graduated_non_convexity = method == "dgr_multiway_gnc";
            variant.certain_sequence_neighbours = method.find("sequence") != std::string::npos;
            multiway.setParameters(variant);
            multiway.reoptimize(variant.graph);
            seconds = seconds_robust - robust_optimisation + multiway.getResult().graph.seconds;
          }
          const auto& r = multiway.getResult();
          score(row, scene, multiway.getPoses(), r.placed, rule);
          scoreEdges(row, scene, multiway.getEdges(), rule);
          if (!out_dir.empty() && method == "dgr_multiway")
            writeEdges((fs::path(out_dir) / (scene.name + "_edges.csv")).string(), scene, multiway.getEdges());
          row.pairs_registered = r.pairs_registered;
          row.edges = r.edges_in_graph;
          row.pruned = r.edges_pruned;
          row.seconds = seconds;
          rows.push_back(row);
          if (!out_dir.empty())
            writeTrajectory((fs::path(out_dir) / (scene.name + "_" + method + ".log")).string(), multiway.getPoses(),
                            r.placed);
        }
      }
      if (std::count(methods.begin(), methods.end(), "o3d_multiway")) {
        if (!quiet)
          std::cerr << scene.name << ": Open3D multi-way (" << scene.files.size() * (scene.files.size() - 1) / 2
                    << " RANSAC pairs) ...\n";
        const pcl_dgr_bench::Open3dMultiwayResult o =
            pcl_dgr_bench::runOpen3dMultiway(scene.files, voxel, seed, o3d_iterations);
        Row row;
        row.scene = scene.name;
        row.method = "o3d_multiway";
        score(row, scene, o.poses, o.placed, rule);
        row.pairs_registered = static_cast<int>(scene.files.size() * (scene.files.size() - 1) / 2);
        row.edges = o.edges;
        row.pruned = o.pruned;
        row.seconds = o.seconds;
        rows.push_back(row);
        if (!out_dir.empty())
          writeTrajectory((fs::path(out_dir) / (scene.name + "_o3d_multiway.log")).string(), o.poses, o.placed);
      }
    }

    std::ostringstream table;
    std::ostringstream rule_text;
    rule_text << rule.max_rotation_deg << " deg / " << rule.max_translation << " m";
    table << "| scene | method | placed | ATE RMSE (m) | ATE max (m) | gt pairs within " << rule_text.str()
          << " | median RE (deg) | median TE (m) | pairs registered | registered right / wrong | wrong kept | edges in "
             "graph | pruned | time (s) |\n"
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    table << std::fixed;
    for (const Row& r : rows)
      table << "| " << r.scene << " | " << r.method << " | " << r.placed << "/" << r.fragments << " | "
            << std::setprecision(3) << r.ate_rmse << " | " << r.ate_max << " | " << r.gt_success << "/" << r.gt_pairs
            << " | " << std::setprecision(2) << r.median_re << " | " << std::setprecision(3) << r.median_te << " | "
            << r.pairs_registered << " | " << r.registered_right << " / " << r.registered_wrong << " | " << r.kept_wrong
            << " | " << r.edges << " | " << r.pruned << " | " << std::setprecision(1) << r.seconds << " |\n";
    if (!out_dir.empty()) {
      std::ofstream csv(fs::path(out_dir) / "results.csv");
      csv << "scene,method,fragments,placed,ate_rmse_m,ate_max_m,gt_pairs,gt_success,median_re_deg,median_te_m,"
             "pairs_registered,registered_right,registered_wrong,kept_wrong,edges_in_graph,edges_pruned,seconds\n"
          << std::setprecision(6);
      for (const Row& r : rows)
        csv << r.scene << "," << r.method << "," << r.fragments << "," << r.placed << "," << r.ate_rmse << ","
            << r.ate_max << "," << r.gt_pairs << "," << r.gt_success << "," << r.median_re << "," << r.median_te << ","
            << r.pairs_registered << "," << r.registered_right << "," << r.registered_wrong << "," << r.kept_wrong
            << "," << r.edges << "," << r.pruned << "," << r.seconds << "\n";
      std::ofstream md(fs::path(out_dir) / "summary.md");
      std::string command = "pcl_dgr_multiway_benchmark";
      for (int i = 1; i < argc; ++i)
        command += std::string(" ") + argv[i];
      md << "# Multi-way registration benchmark\n\nCommand: `" << command << "`\n\n" << table.str();
      if (!csv || !md)
        throw std::runtime_error("cannot write the results in '" + out_dir + "'");
    }
    if (args.has("json")) {
      std::ostringstream list;
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const Row& r = rows[k];
        JsonObject o;
        o.str("scene", r.scene).str("method", r.method).num("fragments", r.fragments).num("placed", r.placed);
        o.num("ate_rmse_m", r.ate_rmse).num("ate_max_m", r.ate_max).num("gt_pairs", r.gt_pairs);
        o.num("gt_success", r.gt_success).num("median_re_deg", r.median_re).num("median_te_m", r.median_te);
        o.num("pairs_registered", r.pairs_registered).num("edges_in_graph", r.edges).num("edges_pruned", r.pruned);
        o.num("registered_right", r.registered_right).num("registered_wrong", r.registered_wrong);
        o.num("kept_wrong", r.kept_wrong);
        o.num("seconds", r.seconds);
        list << (k ? ", " : "") << o.dump();
      }
      std::cout << "{\"results\": [" << list.str() << "]}\n";
    } else {
      std::cout << table.str();
    }
    return kOk;
  });
}
