// pcl_dgr_multiway: globally consistent poses for many fragments (pairwise DGR + robust pose graph).
#include "common/cli.h"
#include "common/multiway_support.h"

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/multiway/dgr_multiway_registration.h>
#include <pcl_dgr/evaluation/trajectory_error.h>
#include <pcl_dgr/version.h>

#include <pcl/console/print.h>

#include <iomanip>
#include <iostream>

using namespace pcl_dgr_cli;

namespace {

const char* kUsage = R"(Usage: pcl_dgr_multiway FRAGMENT... [options]
       pcl_dgr_multiway --list FILE [options]

Registers many fragments (PLY or PCD) of one scene: pairwise Deep Global Registration between the
candidate pairs, then a pose graph with line processes that prunes wrong registrations. Prints the
pose of every fragment in the frame of the first (p_first = T_k p_k), in input order.

Options:
  --list FILE             the fragments, one path per line (relative to FILE's folder), instead of
                          positional arguments
  --preset NAME           indoor (5 cm voxels, default) or outdoor (30 cm)
  --voxel METRES          voxel size of the pairwise registrations
  --optimizer NAME        robust (line processes, default) | least-squares (no robust kernel)
  --all-pairs-up-to N     register every pair up to N fragments (default 40) ...
  --window N              ... else neighbours within N in input order (default 3) ...
  --loop-candidates N     ... plus N loop candidates per fragment by descriptor similarity (default 6)
  --odometry FILE         relative poses the caller trusts, gt.log format ('i j n' + 4x4 T with
                          p_i = T p_j; indices in input order), e.g. a LiDAR odometry between
                          consecutive scans: certain edges in the graph, those pairs not registered
  --refine-odometry       the --odometry pairs are registered too and enter the graph beside the
                          odometry, which keeps a tenth of its weight (a drifting odometry)
  --odometry-candidates N ... plus N candidates per fragment nearest by the odometry's positions,
                          within 30 m (default 0; a LiDAR drive: --preset outdoor --window 1
                          --loop-candidates 0 --odometry-candidates 3)
  --seed N                seed of the random choices (default 0)
  --threads N             OpenMP threads (default: all)
  --trajectory FILE       write the poses as a trajectory log (`k k n` + 4x4 per fragment)
  --save-fused FILE       write the placed fragments, voxelised and coloured per fragment (PLY/PCD)
  --gt-log FILE           3DMatch-style gt.log (T maps j into i): print the relative pose error of
                          every ground-truth pair; fragments are matched by the K of cloud_bin_K in
                          their file names, else by input order
  --gt-trajectory FILE    true poses as a trajectory log in input order: print the ATE
  --json                  print one JSON object instead of text
  --quiet                 no progress bar, no PCL warnings
  --version               print the version
  -h, --help              this help

Exit status: 0 every fragment placed, 3 some fragments could not be placed (their pose is null),
1 runtime error (unreadable file, empty cloud, ...), 2 usage error.
)";

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_multiway", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help", "json", "quiet", "version", "refine-odometry"},
                    {"list", "preset", "voxel", "optimizer", "all-pairs-up-to", "window", "loop-candidates", "seed",
                     "threads", "trajectory", "save-fused", "gt-log", "gt-trajectory", "odometry",
                     "odometry-candidates"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    std::vector<std::string> files = args.positional();
    if (args.has("list")) {
      if (!files.empty())
        throw UsageError("give the fragments either as arguments or with --list, not both");
      files = readFragmentList(args.get("list"));
    }
    if (files.size() < 2)
      throw UsageError("expected at least two fragments, got " + std::to_string(files.size()));
    const bool quiet = args.has("quiet") || args.has("json");
    // Pairs that do not overlap fail by design; their warnings would drown the output.
    pcl::console::setVerbosityLevel(pcl::console::L_ERROR);

    pcl::registration::DGRMultiwayParameters params;
    params.pairwise = params.pairwiseFrom(pcl_dgr::DGRParameters::preset(args.get("preset", "indoor")));
    params.pairwise.voxel_size = args.getDouble("voxel", params.pairwise.voxel_size);
    const std::string optimizer = args.get("optimizer", "robust");
    if (optimizer == "robust")
      params.graph.robust = true;
    else if (optimizer == "least-squares")
      params.graph.robust = false;
    else
      throw UsageError("--optimizer must be 'robust' or 'least-squares'");
    params.pairs.all_pairs_up_to = static_cast<int>(args.getInt("all-pairs-up-to", params.pairs.all_pairs_up_to));
    params.pairs.sequence_window = static_cast<int>(args.getInt("window", params.pairs.sequence_window));
    params.pairs.loop_candidates = static_cast<int>(args.getInt("loop-candidates", params.pairs.loop_candidates));
    params.pairs.odometry_candidates =
        static_cast<int>(args.getInt("odometry-candidates", params.pairs.odometry_candidates));
    if (params.pairs.all_pairs_up_to < 0 || params.pairs.sequence_window < 1 || params.pairs.loop_candidates < 0 ||
        params.pairs.odometry_candidates < 0)
      throw UsageError("--all-pairs-up-to, --loop-candidates and --odometry-candidates must be >= 0, --window >= 1");
    params.pairwise.seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    params.pairwise.threads = static_cast<int>(args.getInt("threads", 0));
    if (params.pairwise.threads < 0)
      throw UsageError("--threads must be >= 0");
    if (const std::string problem = params.pairwise.validate(); !problem.empty())
      throw UsageError(problem);

    // Ground truth is read before the work, so that a bad file fails fast.
    std::vector<pcl_dgr::io::GtLogEntry> gt_log, gt_trajectory, odometry;
    if (args.has("odometry")) {
      odometry = pcl_dgr::io::readGtLog(args.get("odometry"));
      for (const auto& e : odometry)
        if (e.i < 0 || e.j < 0 || e.i >= static_cast<int>(files.size()) || e.j >= static_cast<int>(files.size()) ||
            e.i == e.j)
          throw UsageError("--odometry: entry (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                           ") does not join two of the " + std::to_string(files.size()) + " fragments");
    }
    if (params.pairs.odometry_candidates > 0 && odometry.empty())
      throw UsageError("--odometry-candidates needs --odometry");
    params.odometry_refinement.enabled = args.has("refine-odometry");
    if (params.odometry_refinement.enabled && odometry.empty())
      throw UsageError("--refine-odometry needs --odometry");
    if (args.has("gt-log"))
      gt_log = pcl_dgr::io::readGtLog(args.get("gt-log"));
    if (args.has("gt-trajectory")) {
      gt_trajectory = pcl_dgr::io::readGtLog(args.get("gt-trajectory"));
      if (gt_trajectory.size() != files.size())
        throw std::runtime_error("--gt-trajectory has " + std::to_string(gt_trajectory.size()) + " poses for " +
                                 std::to_string(files.size()) + " fragments");
    }

    const auto start = std::chrono::steady_clock::now();
    pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ> multiway;
    multiway.setParameters(params);
    {
      ProgressBar reading(files.size(), "reading  ", !quiet);
      for (std::size_t k = 0; k < files.size(); ++k) {
        auto cloud = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(files[k]);
        if (cloud->empty())
          throw std::runtime_error("'" + files[k] + "' contains no points");
        multiway.addPointCloud(cloud);
        reading.update(k + 1);
      }
    }
    for (const auto& e : odometry)
      multiway.addOdometryEdge(e.i, e.j, e.transform);
    const double seconds_reading = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::unique_ptr<ProgressBar> pairs_bar;
    multiway.setProgressCallback([&](std::size_t done, std::size_t total) {
      if (!pairs_bar)
        pairs_bar = std::make_unique<ProgressBar>(total, "pairs    ", !quiet);
      pairs_bar->update(done);
    });
    const bool placed_all = multiway.compute();
    if (pairs_bar)
      pairs_bar->finish();
    const auto& result = multiway.getResult();
    if (multiway.getPoses().empty()) // refused before any pose was estimated
      throw std::runtime_error(result.message);
    const double seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::vector<Eigen::Matrix4d>& poses = multiway.getPoses();

    if (args.has("trajectory"))
      writeTrajectory(args.get("trajectory"), poses, result.placed);
    if (args.has("save-fused"))
      pcl_dgr::io::savePointCloud(args.get("save-fused"),
                                  *fuseFragments<pcl::PointXYZ>(multiway.getVoxelisedClouds(), poses, result.placed,
                                                                params.pairwise.voxel_size));

    const std::vector<PairError> pair_errors =
        gt_log.empty() ? std::vector<PairError>{} : relativeErrors(files, poses, result.placed, gt_log);
    pcl_dgr::evaluation::AbsoluteTrajectoryError ate;
    bool have_ate = false;
    if (!gt_trajectory.empty()) {
      std::vector<Eigen::Matrix4d> truth;
      for (const auto& e : gt_trajectory)
        truth.push_back(e.transform);
      if (std::count(result.placed.begin(), result.placed.end(), 1) > 0) {
        ate = pcl_dgr::evaluation::absoluteTrajectoryError(poses, truth, result.placed);
        have_ate = true;
      }
    }

    if (args.has("json")) {
      std::ostringstream pose_list, edge_list, error_list, file_list;
      for (std::size_t k = 0; k < poses.size(); ++k) {
        pose_list << (k ? ", " : "") << (result.placed[k] ? Json::matrix(poses[k]) : "null");
        file_list << (k ? ", " : "") << Json::quote(files[k]);
      }
      std::size_t n = 0;
      for (const auto& e : multiway.getEdges()) {
        JsonObject o;
        o.num("i", e.i).num("j", e.j).raw("pose", Json::matrix(e.transformation)).num("confidence", e.confidence);
        o.boolean("converged", e.converged).boolean("odometry", e.odometry).boolean("in_graph", e.in_graph);
        o.boolean("kept", e.kept).num("line_process", e.line_process).num("correspondences", e.correspondences);
        o.str("path", pcl_dgr::core::toString(e.path)).num("seconds", e.seconds).str("message", e.message);
        edge_list << (n++ ? ", " : "") << o.dump();
      }
      for (std::size_t k = 0; k < pair_errors.size(); ++k) {
        const PairError& p = pair_errors[k];
        JsonObject o;
        o.num("i", p.gt_i).num("j", p.gt_j).boolean("placed", p.placed);
        o.num("rotation_error_deg", p.placed ? p.rotation_error_deg : NAN);
        o.num("translation_error_m", p.placed ? p.translation_error_m : NAN).boolean("success", p.success());
        error_list << (k ? ", " : "") << o.dump();
      }
      JsonObject out;
      out.raw("files", "[" + file_list.str() + "]");
      out.boolean("success", placed_all).str("message", result.message);
      out.raw("poses", "[" + pose_list.str() + "]");
      out.raw("edges", "[" + edge_list.str() + "]");
      out.num("pairs_registered", result.pairs_registered).num("edges_in_graph", result.edges_in_graph);
      out.num("edges_pruned", result.edges_pruned);
      JsonObject timings;
      timings.num("reading", seconds_reading).num("features", result.seconds_features);
      timings.num("pairs", result.seconds_pairs).num("graph", result.seconds_graph).num("total", seconds_total);
      out.raw("timings_s", timings.dump());
      if (!gt_log.empty()) {
        out.raw("gt_pairs", "[" + error_list.str() + "]");
        out.num("gt_pairs_success", static_cast<double>(std::count_if(pair_errors.begin(), pair_errors.end(),
                                                                      [](const PairError& p) { return p.success(); })));
      }
      if (have_ate)
        out.num("ate_rmse_m", ate.rmse).num("ate_max_m", ate.max);
      std::cout << out.dump() << "\n";
    } else {
      std::cout << std::fixed << std::setprecision(6);
      for (std::size_t k = 0; k < poses.size(); ++k) {
        std::cout << "fragment " << k << ": " << files[k] << "\n";
        if (result.placed[k])
          std::cout << poses[k] << "\n";
        else
          std::cout << "not placed\n";
      }
      std::cout << result.message << "\n"
                << result.pairs_registered << " pairs registered, " << result.edges_in_graph << " edges in the graph, "
                << result.edges_pruned << " pruned\n";
      if (!gt_log.empty()) {
        int ok = 0;
        for (const PairError& p : pair_errors) {
          std::cout << "gt pair " << p.gt_i << " " << p.gt_j << ": ";
          if (p.placed)
            std::cout << std::setprecision(2) << "RE " << p.rotation_error_deg << " deg, TE " << p.translation_error_m
                      << " m " << (p.success() ? "(success)" : "(failure)") << "\n";
          else
            std::cout << "not placed (failure)\n";
          ok += p.success() ? 1 : 0;
        }
        std::cout << ok << " of " << pair_errors.size() << " ground-truth pairs within 15 deg / 0.3 m\n";
      }
      if (have_ate)
        std::cout << std::setprecision(4) << "ATE RMSE " << ate.rmse << " m (max " << ate.max << " m)\n";
      std::cout << std::setprecision(3) << "time (s): reading " << seconds_reading << "  features "
                << result.seconds_features << "  pairs " << result.seconds_pairs << "  graph " << result.seconds_graph
                << "  total " << seconds_total << "\n";
    }
    return placed_all ? kOk : kNotConverged;
  });
}
