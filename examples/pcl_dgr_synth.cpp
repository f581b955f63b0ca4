// pcl_dgr_synth: writes a synthetic indoor registration dataset (fragments + ground-truth pairs
// with controlled overlap) to a folder, in the layout and formats of the real data in shared/data;
// with --sequence, scan sequences for multi-way registration in the 3DMatch/Redwood layout; with
// --objects, single-view range scans of small synthetic objects in the pair layout.
//
// Exit codes: 0 success, 1 runtime failure (generation or I/O), 2 usage error.
#include "common/cli.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/synth/synth.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>


namespace fs = std::filesystem;
namespace synth = pcl_dgr::synth;

namespace {

using pcl_dgr_cli::UsageError;

const char* kUsage = R"(Usage: pcl_dgr_synth --out DIR [options]
       pcl_dgr_synth --sequence --out DIR [sequence options]
       pcl_dgr_synth --objects --out DIR [object options]
       pcl_dgr_synth --streets --out DIR [street options]

Generates synthetic indoor scenes, scans them with a virtual Kinect-like RGB-D camera, fuses
fragments (TSDF, 3DMatch style) and selects fragment pairs with exact ground truth whose overlap
is spread evenly over [min-overlap, max-overlap].

Output:
  DIR/fragments/scene_XXX/frag_YYY.ply       binary little-endian float x,y,z (fragment frame)
  DIR/fragments/scene_XXX/frag_YYY.info.txt  'scene_XXX synth first last' + 4x4 fragment->world pose
  DIR/pairs.txt     src tgt + 16 numbers, row-major T with p_tgt = T * p_src (paths relative to DIR)
  DIR/overlaps.txt  src tgt overlap (share of src points within the threshold of tgt after T)
  DIR/unrelated.txt with --unrelated: pairs of fragments of two different rooms, which no pose
                    registers; their T is a translation of 1000 m, so no estimate counts as right
  DIR/PROVENANCE.md generator version, seed, parameters, statistics

Options:
  --out DIR                  output folder (created; existing generator files are overwritten)
  --seed S                   random seed (default 0); same seed and options -> same data
  --scenes N                 number of rooms (default 10)
  --pairs N                  number of pairs (default 200)
  --unrelated N              also write N pairs of fragments of different rooms (default 0)
  --min-overlap F            lower end of the overlap range (default 0.1)
  --max-overlap F            upper end of the overlap range (default 0.9)
  --bin-width F              pairs are spread evenly over bins of this width (default 0.1)
  --overlap-threshold M      distance for the overlap ratio, metres (default 0.025)
  --frames-per-fragment K    depth frames fused per fragment (default 25)
  --fragments-per-scene M    clips per scene (default: chosen from --pairs and --scenes)
  --voxel M                  fusion grid, metres (default 0.006, as 3DMatch)
  --fusion tsdf|average      fusion method (default tsdf)
  --width W --height H       rendered depth resolution (default 320x240; Kinect intrinsics scaled)
  --max-points N             cap on points per fragment (default 0 = none)
  --threads T                OpenMP threads (default: OpenMP default)
  --no-noise                 ideal depth (no noise, no missing data): for debugging
  --json                     print a JSON summary on stdout
  --quiet                    no progress bar
  --version                  print the version
  --help                     this text

Sequence mode (--sequence): per room ONE continuous hand-held trajectory that walks a loop
through the room more than once (so late fragments revisit early ones: loop closures), cut into
consecutive fragments, as Augmented ICL-NUIM. For multi-way registration benchmarks.

Output:
  DIR/scene_XXX/cloud_bin_K.ply     fragment K = 0..M-1 in trajectory order (binary float x,y,z,
                                    fragment frame = camera frame of its first depth frame)
  DIR/scene_XXX/gt.log              3DMatch/Redwood format: 'i j M' + 4x4 T_ij with p_i = T_ij p_j,
                                    for every pair i < j whose overlap is >= --pair-overlap
  DIR/scene_XXX/gt_overlap.log      'i,j,overlap' for the same pairs (share of the points of j
                                    within --overlap-threshold of fragment i after T_ij)
  DIR/scene_XXX/trajectory.log      Open3D .log trajectory: 'k k M' + 4x4 P_k with p_0 = P_k p_k
  DIR/scene_XXX/fragments.txt       the PLY files in order, relative to DIR/scene_XXX
  DIR/PROVENANCE.md                 generator version, seed, command, parameters, per-room statistics

Sequence options (with --out, --seed, --scenes [rooms 0..N-1 of the seed], --frames-per-fragment,
--overlap-threshold, --voxel, --fusion, --width/--height, --max-points, --threads, --no-noise,
--json, --quiet; the pair options --pairs, --unrelated, --min-overlap, --max-overlap,
--bin-width and --fragments-per-scene do not apply):
  --sequence                 write scan sequences instead of a pair dataset
  --fragments-per-sequence M fragments per room (default 30)
  --loops F                  times the loop is walked (default 1.5)
  --pair-overlap F           minimum overlap of the gt.log pairs (default 0.3, as 3DMatch)

Object mode (--objects): small statue-like objects (compounds of ellipsoids, cylinders and
boxes; largest extent log-uniform in [min-size, max-size]), each scanned from a ring of views
(every 360/V deg from a random start, elevation -10..45 deg) as single-view range scans with the
Kinect-like sensor at sensor scale (object 0.7 m, camera 1-2.2 m away), then scaled down to the
object's size (noise and spacing scale along). Output in the layout of the pair mode:
  DIR/fragments/scene_XXX/frag_YYY.ply       view YYY of object XXX (its camera frame, metres)
  DIR/fragments/scene_XXX/frag_YYY.info.txt  'scene_XXX synth 0 F-1' + 4x4 camera->object pose
  DIR/pairs.txt, DIR/overlaps.txt, DIR/unrelated.txt (pairs of views of two different objects),
  DIR/PROVENANCE.md (object sizes, points per view, spacing, overlap threshold, histogram)
Overlap: share of source points within 2.5 x the median point spacing (scaled with each
object) of a target point after T.

Object options (with --out, --seed, --scenes [objects, default 6], --pairs [default 60],
--unrelated, --min-overlap [default 0.3], --max-overlap [default 0.95], --bin-width,
--width/--height [default 640x480], --threads, --no-noise, --json, --quiet):
  --objects                  write object scans instead of room fragments
  --views V                  views per object (default 8)
  --min-size M               smallest largest-extent of an object, metres (default 0.1)
  --max-size M               largest largest-extent of an object, metres (default 0.6)
  --frames-per-view K        depth frames per view, K > 1 fused by voxel averaging (default 1)
  --clutter N                objects in clutter: each pair's target is a wider view of the
                             object on a table among N other objects (1.3-2x as far along the
                             same ray), as in PCL's alignment tutorial; frag_YYY numbered after
                             the object's own views (default 0: off)

Street mode (--streets): city blocks (facades with recessed windows, balconies, yards with hedges
and fences, parked cars, poles, trees with scattered foliage returns, kerbed sidewalks, sloped
ground) scanned by a spinning LiDAR on a car that drives around each block twice, the second
lap in the opposite direction in the other lane, among moving cars; the sweep is distorted by
the car's motion, as raw scans are. Pairs are 10-30 m apart (the KITTI protocol's rule), spread
evenly over distance bins, a share of them revisits from the other lap. Same layout as above:
  DIR/fragments/scene_XXX/frag_YYY.ply       scan YYY of block XXX (sensor frame: x forward, z up)
  DIR/fragments/scene_XXX/frag_YYY.info.txt  'scene_XXX synth 0 0' + 4x4 sensor->world at mid-sweep
  DIR/pairs.txt, DIR/overlaps.txt, DIR/distances.txt ('distance_m revisit' per pair), PROVENANCE.md

Street options (with --out, --seed, --scenes [blocks, default 4], --pairs [default 100],
--bin-width [metres, default 5], --threads, --no-noise, --json, --quiet):
  --streets                  write street LiDAR scans instead of room fragments
  --lidar hdl64|hdl32|128    beam pattern (default hdl64, as KITTI)
  --min-distance M           closest pair, metres between the sensors (default 10)
  --max-distance M           farthest pair (default 30)
  --revisit-share F          share of pairs across the two laps (default 0.3)
  --moving-cars N            cars driving around each block (default 5)
  --scan-spacing M           metres driven between candidate scans (default 2; with --sequence
                             between keyframes, default 5)

Street sequences (--streets --sequence): per block ONE drive, both laps, as a keyframe sequence
for multi-way registration and loop closure (the second lap revisits the first in the opposite
direction), with the drifting odometry a mapping back end gets between consecutive keyframes:
  DIR/scene_XXX/cloud_bin_K.ply     keyframe K in drive order (sensor frame at mid-sweep)
  DIR/scene_XXX/fragments.txt, gt.log (every pair within --pair-distance), gt_overlap.log,
  trajectory.log                    as in --sequence
  DIR/scene_XXX/odometry.log        'k k+1 M' + 4x4 O_k with p_k = O_k p_{k+1}: the true motion
                                    times a random error per step
  DIR/scene_XXX/revisits.txt        'i j revisit' per gt.log pair (1: keyframes of different laps)
Options (with --scenes [blocks, default 1], --lidar, --moving-cars, --scan-spacing, --seed,
--threads, --no-noise, --json, --quiet):
  --pair-distance M          gt.log pairs: keyframes at most this far apart (default 15)
  --odometry-noise F         per-step translation error, per axis, as a share of the step (default 0.02)
  --odometry-rotation-noise D  per-step heading error, degrees per metre driven (default 0.05)
)";

double parseDouble(const std::string& opt, const std::string& v)
{
  try {
    std::size_t pos = 0;
    const double d = std::stod(v, &pos);
    if (pos != v.size() || !std::isfinite(d))
      throw std::invalid_argument("");
    return d;
  } catch (const std::exception&) {
    throw UsageError(opt + ": not a number: '" + v + "'");
  }
}

long long parseInt(const std::string& opt, const std::string& v, long long lo, long long hi)
{
  long long x = 0;
  try {
    std::size_t pos = 0;
    x = std::stoll(v, &pos);
    if (pos != v.size())
      throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw UsageError(opt + ": not an integer: '" + v + "'");
  }
  if (x < lo || x > hi)
    throw UsageError(opt + ": " + v + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

std::uint64_t parseSeed(const std::string& v)
{
  try {
    std::size_t pos = 0;
    if (!v.empty() && v[0] == '-')
      throw std::invalid_argument("");
    const unsigned long long s = std::stoull(v, &pos, 0);
    if (pos != v.size())
      throw std::invalid_argument("");
    return s;
  } catch (const std::exception&) {
    throw UsageError("--seed: not a non-negative integer: '" + v + "'");
  }
}

struct Options {
  std::string out;
  std::uint64_t seed = 0;
  int unrelated = 0;
  bool json = false, quiet = false;
  bool sequence = false;
  bool objects = false;
  synth::DatasetParams params;
  synth::ObjectScanParams object_params; ///< with --objects
  synth::SequenceParams sequence_params; ///< with --sequence; its base is `params`
  bool streets = false;
  synth::StreetScanParams street_params; ///< with --streets
  synth::StreetDriveParams drive_params; ///< with --streets --sequence; its base is street_params
};

Options parse(const pcl_dgr_cli::Args& args)
{
  Options o;
  if (!args.positional().empty())
    throw UsageError("unexpected argument '" + args.positional().front() + "'");
  auto given = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (args.has(n))
        return std::string("--") + n;
    return std::string();
  };
  const std::string room_option = given({"overlap-threshold", "frames-per-fragment", "fragments-per-scene", "voxel",
                                         "fusion", "max-points", "fragments-per-sequence", "loops", "pair-overlap"});
  const std::string object_option = given({"views", "min-size", "max-size", "frames-per-view", "clutter"});
  const std::string pair_option =
      given({"pairs", "unrelated", "min-overlap", "max-overlap", "bin-width", "fragments-per-scene"});
  const std::string sequence_option = given({"fragments-per-sequence", "loops", "pair-overlap"});
  const std::string street_option =
      given({"lidar", "min-distance", "max-distance", "revisit-share", "moving-cars", "scan-spacing"});
  const std::string drive_option = given({"pair-distance", "odometry-noise", "odometry-rotation-noise"});
  auto integer = [&](const char* name, long long lo, long long hi, long long fallback) {
    return args.has(name) ? parseInt(std::string("--") + name, args.get(name), lo, hi) : fallback;
  };
  auto number = [&](const char* name, double fallback) {
    return args.has(name) ? parseDouble(std::string("--") + name, args.get(name)) : fallback;
  };

  o.out = args.get("out");
  if (args.has("seed"))
    o.seed = parseSeed(args.get("seed"));
  synth::DatasetParams& d = o.params;
  d.num_scenes = static_cast<int>(integer("scenes", 1, 100000, d.num_scenes));
  d.num_pairs = static_cast<int>(integer("pairs", 0, 10000000, d.num_pairs));
  o.unrelated = static_cast<int>(integer("unrelated", 0, 10000000, o.unrelated));
  d.min_overlap = number("min-overlap", d.min_overlap);
  d.max_overlap = number("max-overlap", d.max_overlap);
  d.bin_width = number("bin-width", d.bin_width);
  d.overlap_threshold = number("overlap-threshold", d.overlap_threshold);
  d.frames_per_fragment = static_cast<int>(integer("frames-per-fragment", 1, 1000, d.frames_per_fragment));
  d.fragments_per_scene = static_cast<int>(integer("fragments-per-scene", 2, 10000, d.fragments_per_scene));
  d.fusion.voxel_size = number("voxel", d.fusion.voxel_size);
  if (args.has("fusion")) {
    const std::string m = args.get("fusion");
    if (m == "tsdf")
      d.fusion.method = synth::FusionMethod::Tsdf;
    else if (m == "average")
      d.fusion.method = synth::FusionMethod::VoxelAverage;
    else
      throw UsageError("--fusion: expected 'tsdf' or 'average', got '" + m + "'");
  }
  const bool size_given = args.has("width") || args.has("height");
  const int width = static_cast<int>(integer("width", 16, 4096, 320));
  const int height = static_cast<int>(integer("height", 12, 4096, 240));
  d.max_points = static_cast<std::size_t>(integer("max-points", 0, 1000000000, static_cast<long long>(d.max_points)));
  d.threads = static_cast<int>(integer("threads", 0, 1024, d.threads));
  if (args.has("no-noise")) {
    d.sensor.enable_noise = false;
    d.sensor.enable_dropout = false;
  }
  o.sequence = args.has("sequence");
  o.objects = args.has("objects");
  synth::ObjectScanParams& q = o.object_params;
  q.views_per_object = static_cast<int>(integer("views", 2, 360, q.views_per_object));
  q.min_size = number("min-size", q.min_size);
  q.max_size = number("max-size", q.max_size);
  q.frames_per_view = static_cast<int>(integer("frames-per-view", 1, 16, q.frames_per_view));
  q.clutter_objects = static_cast<int>(integer("clutter", 0, 16, q.clutter_objects));
  synth::SequenceParams& sq = o.sequence_params;
  sq.fragments = static_cast<int>(integer("fragments-per-sequence", 2, 100000, sq.fragments));
  sq.loops = number("loops", sq.loops);
  sq.pair_min_overlap = number("pair-overlap", sq.pair_min_overlap);
  o.json = args.has("json");
  o.quiet = args.has("quiet");

  if (o.out.empty())
    throw UsageError("--out DIR is required");
  o.streets = args.has("streets");
  if (o.streets) {
    if (o.objects)
      throw UsageError("--streets does not combine with --objects");
    const std::string other = !room_option.empty() ? room_option
                              : !object_option.empty()
                                  ? object_option
                                  : given({"unrelated", "min-overlap", "max-overlap", "width", "height"});
    if (!other.empty())
      throw UsageError(other + " does not apply to --streets");
    synth::StreetScanParams& st = o.street_params;
    if (args.has("scenes"))
      st.num_streets = d.num_scenes;
    if (args.has("pairs"))
      st.num_pairs = d.num_pairs;
    if (args.has("lidar")) {
      try {
        st.lidar = synth::LidarModel::byName(args.get("lidar"));
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--lidar: ") + e.what());
      }
    }
    st.min_distance = number("min-distance", st.min_distance);
    st.max_distance = number("max-distance", st.max_distance);
    st.revisit_share = number("revisit-share", st.revisit_share);
    if (args.has("bin-width"))
      st.bin_width = d.bin_width;
    st.moving_cars = static_cast<int>(integer("moving-cars", 0, 1000, st.moving_cars));
    st.scan_spacing = number("scan-spacing", st.scan_spacing);
    st.threads = d.threads;
    st.noise = d.sensor.enable_noise;
    if (o.sequence) {
      const std::string pair_only = given({"pairs", "min-distance", "max-distance", "revisit-share", "bin-width"});
      if (!pair_only.empty())
        throw UsageError(pair_only + " does not apply to --streets --sequence");
      if (!args.has("scenes"))
        st.num_streets = 1;
      if (!args.has("scan-spacing"))
        st.scan_spacing = 5;
      synth::StreetDriveParams& dr = o.drive_params;
      dr.base = st;
      dr.pair_max_distance = number("pair-distance", dr.pair_max_distance);
      dr.odometry_translation_noise = number("odometry-noise", dr.odometry_translation_noise);
      dr.odometry_rotation_noise_deg = number("odometry-rotation-noise", dr.odometry_rotation_noise_deg);
      const std::string problem = synth::validate(dr);
      if (!problem.empty())
        throw UsageError(problem);
      return o;
    }
    if (!drive_option.empty())
      throw UsageError(drive_option + " needs --streets --sequence");
    const std::string problem = synth::validate(st);
    if (!problem.empty())
      throw UsageError(problem);
    return o;
  }
  if (!street_option.empty())
    throw UsageError(street_option + " needs --streets");
  if (!drive_option.empty())
    throw UsageError(drive_option + " needs --streets --sequence");
  if (o.objects) {
    if (o.sequence)
      throw UsageError("--sequence does not apply to --objects");
    if (!room_option.empty())
      throw UsageError(room_option + " does not apply to --objects");
    if (args.has("scenes"))
      q.num_objects = d.num_scenes;
    if (args.has("pairs"))
      q.num_pairs = d.num_pairs;
    if (args.has("min-overlap"))
      q.min_overlap = d.min_overlap;
    if (args.has("max-overlap"))
      q.max_overlap = d.max_overlap;
    if (args.has("bin-width"))
      q.bin_width = d.bin_width;
    if (size_given)
      q.camera = synth::CameraIntrinsics::kinect(width, height);
    q.threads = d.threads;
    q.noise = d.sensor.enable_noise;
    const std::string problem = synth::validate(q);
    if (!problem.empty())
      throw UsageError(problem);
    return o;
  }
  if (!object_option.empty())
    throw UsageError(object_option + " needs --objects");
  if (size_given)
    d.camera = synth::CameraIntrinsics::kinect(width, height);
  if (o.sequence) {
    if (!pair_option.empty())
      throw UsageError(pair_option + " does not apply to --sequence");
    sq.frames_per_fragment = d.frames_per_fragment;
    sq.base = d;
    const std::string problem = synth::validate(sq);
    if (!problem.empty())
      throw UsageError(problem);
    return o;
  }
  if (!sequence_option.empty())
    throw UsageError(sequence_option + " needs --sequence");
  const std::string problem = synth::validate(d);
  if (!problem.empty())
    throw UsageError(problem);
  return o;
}

/// The generators report (stage, done, total); each stage gets its own progress bar.
class Progress {
public:
  explicit Progress(bool enabled) : enabled_(enabled) {}
  void operator()(const std::string& stage, std::size_t done, std::size_t total)
  {
    if (!enabled_ || total == 0)
      return;
    if (!bar_ || stage != stage_ || total != total_) {
      finish();
      bar_ = std::make_unique<pcl_dgr_cli::ProgressBar>(total, stage);
      stage_ = stage;
      total_ = total;
    }
    bar_->update(done);
  }
  void finish()
  {
    if (bar_)
      bar_->finish();
  }

private:
  bool enabled_;
  std::string stage_;
  std::size_t total_ = 0;
  std::unique_ptr<pcl_dgr_cli::ProgressBar> bar_;
};

bool littleEndian()
{
  const std::uint16_t x = 1;
  unsigned char c;
  std::memcpy(&c, &x, 1);
  return c == 1;
}

/// Binary little-endian PLY with float x, y, z only (the exact layout of the 3DMatch fragments).
void writePly(const fs::path& file, const std::vector<Eigen::Vector3f>& pts)
{
  std::ofstream f(file, std::ios::binary);
  if (!f)
    throw std::runtime_error("cannot write '" + file.string() + "'");
  f << "ply\nformat binary_little_endian 1.0\ncomment pcl_dgr synthetic fragment (metres, fragment frame)\n"
    << "element vertex " << pts.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::vector<float> buf(3 * pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (int a = 0; a < 3; ++a)
      buf[3 * i + a] = pts[i][a];
  if (!littleEndian())
    for (float& v : buf) {
      unsigned char b[4];
      std::memcpy(b, &v, 4);
      std::swap(b[0], b[3]);
      std::swap(b[1], b[2]);
      std::memcpy(&v, b, 4);
    }
  f.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size() * sizeof(float)));
  if (!f)
    throw std::runtime_error("write failed: '" + file.string() + "'");
}

std::string fragmentPath(const synth::Fragment& f)
{
  char buf[64];
  std::snprintf(buf, sizeof(buf), "fragments/scene_%03d/frag_%03d", f.scene, f.index);
  return buf;
}

std::string matrixRow(const Eigen::Matrix4d& m)
{
  std::ostringstream s;
  s << std::setprecision(17);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      s << (r || c ? " " : "") << m(r, c);
  return s.str();
}

std::string jsonEscape(const std::string& in)
{
  std::string out;
  for (char c : in) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n')
      out += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof(b), "\\u%04x", c);
      out += b;
    } else
      out += c;
  }
  return out;
}

/// Fragment PLYs and poses, pairs.txt, overlaps.txt and (with --unrelated) unrelated.txt: shared
/// by the room and the object mode.
void writeFragmentsAndPairs(const Options& o, const std::vector<synth::Fragment>& fragments,
                            const std::vector<synth::FragmentPair>& pair_list, std::size_t num_scenes)
{
  const fs::path root(o.out);
  for (const synth::Fragment& f : fragments) {
    const std::string rel = fragmentPath(f);
    fs::create_directories((root / rel).parent_path());
    writePly(root / (rel + ".ply"), f.points);
    std::ofstream info(root / (rel + ".info.txt"));
    char head[96];
    std::snprintf(head, sizeof(head), "scene_%03d\tsynth\t%d\t%d\n", f.scene, 0,
                  static_cast<int>(f.frame_poses.size()) - 1);
    info << head << std::setprecision(17);
    for (int r = 0; r < 4; ++r)
      info << f.pose(r, 0) << "\t" << f.pose(r, 1) << "\t" << f.pose(r, 2) << "\t" << f.pose(r, 3) << "\n";
    if (!info)
      throw std::runtime_error("cannot write '" + (root / (rel + ".info.txt")).string() + "'");
  }
  std::ofstream pairs(root / "pairs.txt"), overlaps(root / "overlaps.txt");
  if (!pairs || !overlaps)
    throw std::runtime_error("cannot write pairs.txt/overlaps.txt in '" + root.string() + "'");
  for (const synth::FragmentPair& p : pair_list) {
    const std::string s = fragmentPath(fragments[p.source]) + ".ply", t = fragmentPath(fragments[p.target]) + ".ply";
    pairs << s << " " << t << " " << matrixRow(p.transform) << "\n";
    overlaps << s << " " << t << " " << std::setprecision(6) << std::fixed << p.overlap << std::defaultfloat << "\n";
  }
  if (!pairs || !overlaps)
    throw std::runtime_error("write failed in '" + root.string() + "'");
  if (o.unrelated > 0) {
    if (num_scenes < 2)
      throw UsageError("--unrelated needs at least two scenes");
    std::ofstream unrelated(root / "unrelated.txt");
    for (int k = 0; k < o.unrelated; ++k) {
      pcl_dgr::core::CounterRng rng(o.seed ^ 0xD1FFull, static_cast<std::uint64_t>(k));
      std::size_t a = 0, b = 0;
      while (fragments[a].scene == fragments[b].scene) {
        a = rng.uniformIndex(fragments.size());
        b = rng.uniformIndex(fragments.size());
      }
      Eigen::Matrix4d impossible = Eigen::Matrix4d::Identity();
      impossible(0, 3) = 1000.0;
      unrelated << fragmentPath(fragments[a]) << ".ply " << fragmentPath(fragments[b]) << ".ply "
                << matrixRow(impossible) << "\n";
    }
    if (!unrelated)
      throw std::runtime_error("cannot write unrelated.txt in '" + root.string() + "'");
  }
}

void writeOutputs(const Options& o, const synth::Dataset& d, const std::string& command, double seconds)
{
  const fs::path root(o.out);
  writeFragmentsAndPairs(o, d.fragments, d.pairs, d.scenes.size());

  const synth::DatasetParams& p = o.params;
  std::size_t points = 0;
  for (const synth::Fragment& f : d.fragments)
    points += f.points.size();
  std::ofstream md(root / "PROVENANCE.md");
  md << "# Synthetic indoor registration data (pcl_dgr_synth)\n\n"
     << "**What this is.** Synthetic rooms (walls with doors/windows/niches, furniture and clutter built from "
        "boxes, cylinders and ellipsoids), scanned by a virtual Kinect-v1-like depth camera (ray casting with "
        "axial/lateral noise, disparity quantisation, projector shadows, dropout) along hand-held clips, and fused "
        "into fragments with a 3DMatch-style TSDF. Nothing here is real sensor data. See docs/synthetic_data.md.\n\n"
     << "* generator: pcl_dgr::synth " << synth::kGeneratorVersion << "\n"
     << "* command: `" << command << "`\n"
     << "* seed: " << o.seed << " (the same seed and parameters reproduce every file bit for bit, whatever --threads)\n"
     << "* scenes: " << d.scenes.size() << ", fragments: " << d.fragments.size() << ", pairs: " << d.pairs.size()
     << ", points: " << points << " (mean " << (d.fragments.empty() ? 0 : points / d.fragments.size())
     << " per fragment)\n"
     << "* time: " << std::fixed << std::setprecision(1) << seconds << " s\n\n"
     << std::defaultfloat << "## Parameters\n\n"
     << "| parameter | value |\n|---|---|\n"
     << "| frames per fragment | " << p.frames_per_fragment << " |\n"
     << "| fragments per scene | "
     << (p.fragments_per_scene > 0 ? p.fragments_per_scene : synth::autoFragmentsPerScene(p)) << " |\n"
     << "| depth image | " << p.camera.width << "x" << p.camera.height << ", fx=" << p.camera.fx
     << " fy=" << p.camera.fy << " cx=" << p.camera.cx << " cy=" << p.camera.cy << " |\n"
     << "| depth range | " << p.sensor.min_range << " - " << p.sensor.max_range << " m |\n"
     << "| axial noise | sigma(z) = " << p.sensor.sigma_a << " + " << p.sensor.sigma_b << " (z - " << p.sensor.sigma_z0
     << ")^2 m (+ angle term), disparity steps 1/" << p.sensor.disparity_subpixel << " px |\n"
     << "| noise / dropout | " << (p.sensor.enable_noise ? "on" : "off") << " / "
     << (p.sensor.enable_dropout ? "on" : "off") << " |\n"
     << "| fusion | " << (p.fusion.method == synth::FusionMethod::Tsdf ? "TSDF" : "voxel average") << ", voxel "
     << p.fusion.voxel_size << " m |\n"
     << "| tracking drift | " << p.drift_translation << " m, " << p.drift_rotation_deg
     << " deg per frame (random walk) |\n"
     << "| overlap | [" << p.min_overlap << ", " << p.max_overlap << "], bins of " << p.bin_width << ", threshold "
     << p.overlap_threshold << " m |\n"
     << "| max points per fragment | " << p.max_points << " (0 = no cap) |\n\n"
     << "## Overlap bins\n\n| bin | pairs | candidates |\n|---|---|---|\n";
  for (std::size_t b = 0; b + 1 < d.bin_edges.size(); ++b)
    md << "| [" << d.bin_edges[b] << ", " << d.bin_edges[b + 1] << ") | " << d.pairs_per_bin[b] << " | "
       << d.candidates_per_bin[b] << " |\n";
  md << "\n## Conventions\n\n"
     << "* Units: metres. Each fragment is in the camera frame (x right, y down, z forward) of its first depth frame; "
        "points lie on the voxel grid of that frame.\n"
     << "* `pairs.txt`: `src tgt` then the row-major 4x4 `T` with `p_tgt = T * p_src`, computed as "
        "`T = inv(P_tgt) * P_src` from the exact fragment poses `P` (also in the `.info.txt` files, fragment -> "
        "world).\n"
     << "* `overlaps.txt`: share of src points within " << p.overlap_threshold << " m of a tgt point after `T`.\n"
     << "* Fragments are fused with slightly wrong poses (simulated tracking drift), so, like real fused data, they "
        "are not perfectly rigid copies of the scene; the ground truth of the reference frames is exact.\n";
  if (!d.warnings.empty()) {
    md << "\n## Warnings\n\n";
    for (const std::string& w : d.warnings)
      md << "* " << w << "\n";
  }
  if (!md)
    throw std::runtime_error("cannot write PROVENANCE.md in '" + root.string() + "'");
}

void printJson(const Options& o, const synth::Dataset& d, double seconds)
{
  std::size_t points = 0;
  for (const synth::Fragment& f : d.fragments)
    points += f.points.size();
  std::ostringstream j;
  j << std::setprecision(6);
  j << "{\"generator\":\"pcl_dgr::synth\",\"version\":\"" << synth::kGeneratorVersion << "\",\"out\":\""
    << jsonEscape(o.out) << "\",\"seed\":" << o.seed << ",\"scenes\":" << d.scenes.size()
    << ",\"fragments\":" << d.fragments.size() << ",\"pairs\":" << d.pairs.size() << ",\"points_total\":" << points
    << ",\"points_mean\":" << (d.fragments.empty() ? 0 : points / d.fragments.size())
    << ",\"frames_per_fragment\":" << o.params.frames_per_fragment << ",\"voxel\":" << o.params.fusion.voxel_size
    << ",\"min_overlap\":" << o.params.min_overlap << ",\"max_overlap\":" << o.params.max_overlap
    << ",\"candidate_pairs\":" << d.candidate_pairs << ",\"bins\":[";
  for (std::size_t b = 0; b + 1 < d.bin_edges.size(); ++b)
    j << (b ? "," : "") << "{\"lo\":" << d.bin_edges[b] << ",\"hi\":" << d.bin_edges[b + 1]
      << ",\"pairs\":" << d.pairs_per_bin[b] << ",\"candidates\":" << d.candidates_per_bin[b] << "}";
  j << "],\"seconds\":{\"total\":" << seconds << ",\"scenes\":" << d.seconds_scenes
    << ",\"fragments\":" << d.seconds_fragments << ",\"pairs\":" << d.seconds_pairs << "},\"warnings\":[";
  for (std::size_t w = 0; w < d.warnings.size(); ++w)
    j << (w ? "," : "") << "\"" << jsonEscape(d.warnings[w]) << "\"";
  j << "]}";
  std::cout << j.str() << std::endl;
}

void writeText(const fs::path& file, const std::string& text)
{
  std::ofstream f(file);
  f << text;
  if (!f)
    throw std::runtime_error("cannot write '" + file.string() + "'");
}

/// What PROVENANCE.md and the JSON summary report of one room (its fragments are not kept).
struct RoomSummary {
  int scene = 0;
  std::string room_type;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  int fragments = 0;
  std::size_t points_min = 0, points_mean = 0, points_max = 0;
  double consecutive_min = 0, consecutive_median = 0, consecutive_max = 0;
  std::size_t pairs = 0;
  int loop_closures = 0, loop_closure_gap = 0;
  synth::SequenceViewStats views;
  double seconds = 0;
};

RoomSummary writeSequence(const fs::path& root, const synth::Sequence& seq, double seconds)
{
  char name[32];
  std::snprintf(name, sizeof(name), "scene_%03d", seq.scene.index);
  const fs::path dir = root / name;
  fs::create_directories(dir);
  std::string list;
  RoomSummary r;
  r.points_min = seq.fragments.empty() ? 0 : seq.fragments.front().points.size();
  std::size_t points = 0;
  for (const synth::Fragment& f : seq.fragments) {
    const std::string ply = "cloud_bin_" + std::to_string(f.index) + ".ply";
    writePly(dir / ply, f.points);
    list += ply + "\n";
    points += f.points.size();
    r.points_min = std::min(r.points_min, f.points.size());
    r.points_max = std::max(r.points_max, f.points.size());
  }
  writeText(dir / "fragments.txt", list);
  writeText(dir / "gt.log", synth::gtLogText(seq));
  writeText(dir / "gt_overlap.log", synth::overlapLogText(seq));
  writeText(dir / "trajectory.log", synth::trajectoryLogText(seq));

  r.scene = seq.scene.index;
  r.room_type = synth::roomTypeName(seq.scene.room_type);
  r.size = seq.scene.room_size;
  r.fragments = static_cast<int>(seq.fragments.size());
  r.points_mean = seq.fragments.empty() ? 0 : points / seq.fragments.size();
  std::vector<double> c = seq.consecutive_overlaps;
  std::sort(c.begin(), c.end());
  if (!c.empty()) {
    r.consecutive_min = c.front();
    r.consecutive_median = c[c.size() / 2];
    r.consecutive_max = c.back();
  }
  r.pairs = seq.pairs.size();
  r.loop_closures = synth::countLoopClosures(seq);
  r.loop_closure_gap = seq.loop_closure_gap;
  r.views = seq.view_stats;
  r.seconds = seconds;
  return r;
}

void writeSequenceProvenance(const Options& o, const std::vector<RoomSummary>& rooms,
                             const std::vector<std::string>& warnings, const std::string& command, double seconds)
{
  const synth::SequenceParams& q = o.sequence_params;
  const synth::DatasetParams& p = q.base;
  const double dt = p.trajectory.clip_duration / std::max(1, q.frames_per_fragment - 1);
  std::ofstream md(fs::path(o.out) / "PROVENANCE.md");
  md << "# Synthetic scan sequences (pcl_dgr_synth --sequence)\n\n"
     << "**What this is.** Synthetic rooms (walls with doors/windows/niches, furniture and clutter built from "
        "boxes, cylinders and ellipsoids), each scanned by a virtual Kinect-v1-like depth camera along ONE continuous "
        "hand-held trajectory that walks a loop through the room "
     << q.loops
     << " times, so that late fragments "
        "revisit the places of early ones (loop closures); the trajectory is cut into consecutive fragments fused with "
        "a 3DMatch-style TSDF, as Augmented ICL-NUIM. Nothing here is real sensor data. See docs/synthetic_data.md.\n\n"
     << "* generator: pcl_dgr::synth " << synth::kGeneratorVersion << " (sequence mode)\n"
     << "* command: `" << command << "`\n"
     << "* seed: " << o.seed
     << " (the same seed and parameters reproduce every file bit for bit, whatever --threads); "
        "rooms 0.."
     << rooms.size() - 1 << " of that seed (the rooms of `pcl_dgr_synth --seed " << o.seed << "`)\n"
     << "* time: " << std::fixed << std::setprecision(1) << seconds << " s\n\n"
     << std::defaultfloat << "## Parameters\n\n"
     << "| parameter | value |\n|---|---|\n"
     << "| fragments per sequence | " << q.fragments << " |\n"
     << "| frames per fragment | " << q.frames_per_fragment << " (one every " << std::setprecision(3) << dt << " s) |\n"
     << std::setprecision(6) << "| loops walked | " << q.loops << " |\n"
     << "| depth image | " << p.camera.width << "x" << p.camera.height << ", fx=" << p.camera.fx
     << " fy=" << p.camera.fy << " cx=" << p.camera.cx << " cy=" << p.camera.cy << " |\n"
     << "| depth range | " << p.sensor.min_range << " - " << p.sensor.max_range << " m |\n"
     << "| noise / dropout | " << (p.sensor.enable_noise ? "on" : "off") << " / "
     << (p.sensor.enable_dropout ? "on" : "off") << " |\n"
     << "| fusion | " << (p.fusion.method == synth::FusionMethod::Tsdf ? "TSDF" : "voxel average") << ", voxel "
     << p.fusion.voxel_size << " m |\n"
     << "| tracking drift | " << p.drift_translation << " m, " << p.drift_rotation_deg
     << " deg per frame (random walk, from zero at each fragment's first frame) |\n"
     << "| overlap | share of the points of j within " << p.overlap_threshold << " m of fragment i after T_ij |\n"
     << "| gt.log pairs | every i < j with overlap >= " << q.pair_min_overlap << " |\n"
     << "| max points per fragment | " << p.max_points << " (0 = no cap) |\n\n"
     << "## Rooms\n\n"
     << "Loop closures: gt.log pairs with j - i >= the gap (half a loop: the camera has turned away and come back). "
        "Frames: how many pass the full view checks of a clip start / only the relaxed ones / neither.\n\n"
     << "| room | type | size (m) | fragments | points per fragment: mean [min, max] | consecutive overlap: min / "
        "median / max "
        "| gt.log pairs | loop closures (gap) | frames: full / relaxed / neither | time (s) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const RoomSummary& r : rooms) {
    char line[512];
    std::snprintf(line, sizeof(line),
                  "| scene_%03d | %s | %.1f x %.1f x %.1f | %d | %zu [%zu, %zu] | %.2f / %.2f / %.2f | %zu | %d (%d) | "
                  "%zu / %zu / %zu | %.1f |\n",
                  r.scene, r.room_type.c_str(), r.size.x(), r.size.y(), r.size.z(), r.fragments, r.points_mean,
                  r.points_min, r.points_max, r.consecutive_min, r.consecutive_median, r.consecutive_max, r.pairs,
                  r.loop_closures, r.loop_closure_gap, r.views.full, r.views.relaxed, r.views.failing, r.seconds);
    md << line;
  }
  md << "\n## Conventions\n\n"
     << "* Units: metres. Each fragment is in the camera frame (x right, y down, z forward) of its first depth frame; "
        "points lie on the voxel grid of that frame. Fragment K holds frames K*"
     << q.frames_per_fragment << " .. K*" << q.frames_per_fragment << "+" << q.frames_per_fragment - 1
     << " of the trajectory.\n"
     << "* `gt.log` (3DMatch/Redwood): entry `i j M` (M = fragments of the room) then the 4x4 `T_ij` with "
        "`p_i = T_ij * p_j`, i.e. `T_ij = inv(P_i) * P_j` from the exact fragment-to-world poses `P`; as in "
        "shared/data/3dmatch, entry (i, j) is the pair source cloud_bin_j, target cloud_bin_i.\n"
     << "* `gt_overlap.log`: `i,j,overlap` for the gt.log pairs.\n"
     << "* `trajectory.log` (Open3D .log): entry `k k M` then `inv(P_0) * P_k`, so `p_0 = P_k * p_k` (the first entry "
        "is "
        "the identity).\n"
     << "* Fragments are fused with slightly wrong poses (simulated tracking drift), so, like real fused data, they "
        "are not perfectly rigid copies of the scene; the poses of the reference frames are exact.\n";
  if (!warnings.empty()) {
    md << "\n## Warnings\n\n";
    for (const std::string& w : warnings)
      md << "* " << w << "\n";
  }
  if (!md)
    throw std::runtime_error("cannot write PROVENANCE.md in '" + o.out + "'");
}

void printSequenceJson(const Options& o, const std::vector<RoomSummary>& rooms,
                       const std::vector<std::string>& warnings, double seconds)
{
  const synth::SequenceParams& q = o.sequence_params;
  std::ostringstream j;
  j << std::setprecision(6);
  j << "{\"generator\":\"pcl_dgr::synth\",\"version\":\"" << synth::kGeneratorVersion
    << "\",\"mode\":\"sequence\",\"out\":\"" << jsonEscape(o.out) << "\",\"seed\":" << o.seed
    << ",\"scenes\":" << rooms.size() << ",\"fragments_per_sequence\":" << q.fragments
    << ",\"frames_per_fragment\":" << q.frames_per_fragment << ",\"loops\":" << q.loops
    << ",\"pair_min_overlap\":" << q.pair_min_overlap << ",\"voxel\":" << q.base.fusion.voxel_size << ",\"rooms\":[";
  for (std::size_t i = 0; i < rooms.size(); ++i) {
    const RoomSummary& r = rooms[i];
    j << (i ? "," : "") << "{\"scene\":" << r.scene << ",\"room_type\":\"" << r.room_type << "\",\"size\":["
      << r.size.x() << "," << r.size.y() << "," << r.size.z() << "],\"fragments\":" << r.fragments
      << ",\"points_mean\":" << r.points_mean << ",\"points_min\":" << r.points_min
      << ",\"points_max\":" << r.points_max << ",\"consecutive_overlap\":{\"min\":" << r.consecutive_min
      << ",\"median\":" << r.consecutive_median << ",\"max\":" << r.consecutive_max << "},\"pairs\":" << r.pairs
      << ",\"loop_closures\":" << r.loop_closures << ",\"loop_closure_gap\":" << r.loop_closure_gap
      << ",\"frames\":{\"full\":" << r.views.full << ",\"relaxed\":" << r.views.relaxed
      << ",\"failing\":" << r.views.failing << "},\"seconds\":" << r.seconds << "}";
  }
  j << "],\"seconds\":{\"total\":" << seconds << "},\"warnings\":[";
  for (std::size_t w = 0; w < warnings.size(); ++w)
    j << (w ? "," : "") << "\"" << jsonEscape(warnings[w]) << "\"";
  j << "]}";
  std::cout << j.str() << std::endl;
}

/// Points per view: min, median, max.
struct CountStats {
  std::size_t min = 0, median = 0, max = 0, total = 0;
};

CountStats viewCounts(const std::vector<synth::Fragment>& views)
{
  CountStats c;
  std::vector<std::size_t> n;
  for (const synth::Fragment& f : views)
    n.push_back(f.points.size());
  if (n.empty())
    return c;
  std::sort(n.begin(), n.end());
  c.min = n.front();
  c.median = n[n.size() / 2];
  c.max = n.back();
  for (std::size_t k : n)
    c.total += k;
  return c;
}

void writeObjectProvenance(const Options& o, const synth::ObjectScanDataset& d, const std::string& command,
                           double seconds)
{
  const synth::ObjectScanParams& q = o.object_params;
  const CountStats c = viewCounts(d.views);
  std::ofstream md(fs::path(o.out) / "PROVENANCE.md");
  md << "# Synthetic object scans (pcl_dgr_synth --objects)\n\n"
     << "**What this is.** Small statue-like objects (compounds of ellipsoids, cylinders and boxes: a body with "
        "attached head, limbs, handles and protrusions, half of them on a plinth or turntable disc), each scanned from "
        "a "
        "ring of views as single-view range scans by a virtual Kinect-v1-like depth camera (ray casting with "
        "axial/lateral "
        "noise, disparity quantisation, projector shadows, dropout). The objects are built and scanned with a largest "
        "extent of "
     << q.build_size
     << " m (the sensor model's working range), then every coordinate is scaled to the "
        "object's drawn size, so noise and spacing scale along. Nothing here is real sensor data. See "
        "docs/synthetic_data.md, \"Object scans\".\n\n"
     << "* generator: pcl_dgr::synth " << synth::kGeneratorVersion << ", object scans " << synth::kObjectScanVersion
     << "\n"
     << "* command: `" << command << "`\n"
     << "* seed: " << o.seed << " (the same seed and parameters reproduce every file bit for bit, whatever --threads)\n"
     << "* objects: " << d.objects.size() << ", views: " << d.views.size() << ", pairs: " << d.pairs.size()
     << ", points per view: median " << c.median << " [min " << c.min << ", max " << c.max << "]\n"
     << "* median point spacing at build scale: " << std::setprecision(4) << d.spacing_build * 1000
     << " mm, overlap "
        "threshold "
     << d.threshold_build * 1000 << " mm (x the object's scale at output scale)\n"
     << std::setprecision(6) << "* time: " << std::fixed << std::setprecision(1) << seconds << " s (objects "
     << d.seconds_objects << ", views " << d.seconds_views << ", pairs " << d.seconds_pairs << ")\n\n"
     << std::defaultfloat << std::setprecision(6) << "## Parameters\n\n"
     << "| parameter | value |\n|---|---|\n"
     << "| objects | " << q.num_objects << " |\n"
     << "| views per object | " << q.views_per_object << " (every " << 360.0 / q.views_per_object
     << " deg from a random start yaw) |\n"
     << "| elevation | " << q.min_elevation_deg << " .. " << q.max_elevation_deg << " deg |\n"
     << "| image fill (largest extent / image height) | " << q.min_fill << " .. " << q.max_fill << " |\n"
     << "| object size (largest extent) | " << q.min_size << " .. " << q.max_size << " m, log-uniform |\n"
     << "| build size | " << q.build_size << " m |\n"
     << "| frames per view | " << q.frames_per_view
     << (q.frames_per_view > 1 ? " (voxel-average fusion)" : " (raw range image)") << " |\n"
     << "| depth image | " << q.camera.width << "x" << q.camera.height << ", fx=" << q.camera.fx
     << " fy=" << q.camera.fy << " cx=" << q.camera.cx << " cy=" << q.camera.cy << " |\n"
     << "| noise / dropout | " << (q.noise ? "on" : "off") << " |\n"
     << "| clutter | ";
  if (q.clutter_objects > 0)
    md << q.clutter_objects << " other objects on a table around each; targets seen from " << q.min_pullback << "-"
       << q.max_pullback << "x as far";
  else
    md << "off";
  md << " |\n"
     << "| overlap | [" << q.min_overlap << ", " << q.max_overlap << "], bins of about " << q.bin_width
     << ", threshold " << q.overlap_threshold_spacings << " x median spacing |\n"
     << "| minimum points per view | " << q.min_points << " |\n\n"
     << "## Objects\n\n| object | kind | parts | plinth/disc | size (m) | extent (m) | views (dropped) | spacing (mm) "
        "| "
        "overlap threshold (mm) |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const synth::ScannedObject& ob : d.objects) {
    char line[512];
    std::snprintf(line, sizeof(line),
                  "| scene_%03d | %s | %d | %s | %.3f | %.3f x %.3f x %.3f | %d (%d) | %.3f | %.3f |\n", ob.scene.index,
                  ob.kind.c_str(), ob.parts, ob.plinth ? "yes" : "no", ob.size, ob.extent.x(), ob.extent.y(),
                  ob.extent.z(), ob.views, ob.dropped_views, ob.spacing * 1000, ob.overlap_threshold * 1000);
    md << line;
  }
  md << "\n## Overlap histogram\n\n| bin | pairs | candidates |\n|---|---|---|\n";
  for (std::size_t b = 0; b + 1 < d.bin_edges.size(); ++b)
    md << "| [" << std::setprecision(3) << d.bin_edges[b] << ", " << d.bin_edges[b + 1] << ") | " << d.pairs_per_bin[b]
       << " | " << d.candidates_per_bin[b] << " |\n";
  md << std::setprecision(6) << "\n## Conventions\n\n"
     << "* Units: metres, at object scale. `scene_XXX` is an object, `frag_YYY` one view of it, in that view's camera "
        "frame (x right, y down, z forward); the `.info.txt` pose is camera -> object frame (object centred on the "
        "origin, z up).\n"
     << "* `pairs.txt`: `src tgt` then the row-major 4x4 `T` with `p_tgt = T * p_src`, `T = inv(P_tgt) * P_src` from "
        "the "
        "exact view poses `P`.\n"
     << "* `overlaps.txt`: share of src points within the object's overlap threshold (table above: "
     << q.overlap_threshold_spacings
     << " x the median spacing of all views, scaled with the object) of a tgt point after `T`.\n";
  if (q.clutter_objects > 0)
    md << "* Objects in clutter: after an object's own views come its cluttered views (the object on a table among "
       << q.clutter_objects
       << " others, seen from farther along a view's ray) and then its models (a view fused with its "
       << q.model_views - 1
       << " nearest ring neighbours, in that view's frame); every pair is a model -> a cluttered view, "
          "and its overlap is that of the two object views it was chosen with.\n";
  if (o.unrelated > 0)
    md << "* `unrelated.txt`: pairs of views of two different objects; `T` is a translation of 1000 m (no pose is "
          "right).\n";
  if (!d.warnings.empty()) {
    md << "\n## Warnings\n\n";
    for (const std::string& w : d.warnings)
      md << "* " << w << "\n";
  }
  if (!md)
    throw std::runtime_error("cannot write PROVENANCE.md in '" + o.out + "'");
}

void printObjectJson(const Options& o, const synth::ObjectScanDataset& d, double seconds)
{
  const CountStats c = viewCounts(d.views);
  std::ostringstream j;
  j << std::setprecision(6);
  j << "{\"generator\":\"pcl_dgr::synth\",\"version\":\"" << synth::kGeneratorVersion
    << "\",\"mode\":\"objects\",\"object_version\":\"" << synth::kObjectScanVersion << "\",\"out\":\""
    << jsonEscape(o.out) << "\",\"seed\":" << o.seed << ",\"objects\":" << d.objects.size()
    << ",\"views\":" << d.views.size() << ",\"pairs\":" << d.pairs.size() << ",\"points_total\":" << c.total
    << ",\"points_per_view\":{\"min\":" << c.min << ",\"median\":" << c.median << ",\"max\":" << c.max
    << "},\"spacing_build\":" << d.spacing_build << ",\"threshold_build\":" << d.threshold_build
    << ",\"object_list\":[";
  for (std::size_t i = 0; i < d.objects.size(); ++i) {
    const synth::ScannedObject& ob = d.objects[i];
    j << (i ? "," : "") << "{\"scene\":" << ob.scene.index << ",\"kind\":\"" << ob.kind << "\",\"parts\":" << ob.parts
      << ",\"size\":" << ob.size << ",\"views\":" << ob.views << ",\"cluttered_views\":" << ob.cluttered_views
      << ",\"dropped_views\":" << ob.dropped_views << ",\"spacing\":" << ob.spacing
      << ",\"overlap_threshold\":" << ob.overlap_threshold << "}";
  }
  j << "],\"bins\":[";
  for (std::size_t b = 0; b + 1 < d.bin_edges.size(); ++b)
    j << (b ? "," : "") << "{\"lo\":" << d.bin_edges[b] << ",\"hi\":" << d.bin_edges[b + 1]
      << ",\"pairs\":" << d.pairs_per_bin[b] << ",\"candidates\":" << d.candidates_per_bin[b] << "}";
  j << "],\"seconds\":{\"total\":" << seconds << ",\"objects\":" << d.seconds_objects
    << ",\"views\":" << d.seconds_views << ",\"pairs\":" << d.seconds_pairs << "},\"warnings\":[";
  for (std::size_t w = 0; w < d.warnings.size(); ++w)
    j << (w ? "," : "") << "\"" << jsonEscape(d.warnings[w]) << "\"";
  j << "]}";
  std::cout << j.str() << std::endl;
}

/// The --objects mode.
void runObjects(const Options& o, const std::string& command)
{
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(!o.quiet);
  const synth::ObjectScanDataset d = synth::generateObjectScans(o.object_params, o.seed, std::ref(progress));
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writeFragmentsAndPairs(o, d.views, d.pairs, d.objects.size());
  writeObjectProvenance(o, d, command, seconds);
  for (const std::string& w : d.warnings)
    std::cerr << "pcl_dgr_synth: warning: " << w << "\n";
  if (o.json)
    printObjectJson(o, d, seconds);
  else
    std::cerr << "pcl_dgr_synth: " << d.objects.size() << " objects, " << d.views.size() << " views, " << d.pairs.size()
              << " pairs in " << std::fixed << std::setprecision(1) << seconds << " s -> " << o.out << "\n";
}

void writeStreetProvenance(const Options& o, const synth::StreetScanDataset& d, const std::string& command,
                           double seconds)
{
  const synth::StreetScanParams& st = o.street_params;
  const CountStats c = viewCounts(d.scans);
  std::ofstream dist(fs::path(o.out) / "distances.txt");
  dist << std::setprecision(6);
  for (std::size_t i = 0; i < d.pairs.size(); ++i)
    dist << d.distances[i] << " " << d.revisit[i] << "\n";
  std::ofstream md(fs::path(o.out) / "PROVENANCE.md");
  int revisits = 0;
  for (int r : d.revisit)
    revisits += r;
  md << "# Synthetic street LiDAR scans (pcl_dgr_synth --streets)\n\n"
     << "**What this is.** City blocks built from analytic primitives (buildings whose facades have recessed "
        "windows, shop fronts, balconies and cornices; yards with hedges and fences; parked cars; street lights and "
        "signs; trees whose canopies are clumps that a beam often passes; kerbed sidewalks; ground sloped up to 4 %), "
        "scanned by a virtual spinning LiDAR ("
     << st.lidar.name << ": " << st.lidar.elevations_deg.size() << " beams, " << st.lidar.columns << " columns, range "
     << st.lidar.min_range << "-" << st.lidar.max_range
     << " m) on a car driving around each block twice, the second lap in the opposite direction in the other "
        "lane, among moving cars. Range noise, per-beam calibration errors, dropouts (random, far, grazing, dark "
        "surfaces) and the motion of the car during the sweep are modelled; points are in the sensor frame at their "
        "firing time (not de-skewed). Nothing here is real sensor data. See docs/synthetic_data.md, \"Streets\".\n\n"
     << "* generator: pcl_dgr::synth " << synth::kGeneratorVersion << ", streets " << synth::kStreetScanVersion << "\n"
     << "* command: `" << command << "`\n"
     << "* seed: " << o.seed << " (the same seed and parameters reproduce every file bit for bit, whatever --threads)\n"
     << "* blocks: " << d.streets.size() << ", scans: " << d.scans.size() << ", pairs: " << d.pairs.size() << " ("
     << revisits << " revisits across laps), points per scan: median " << c.median << " [min " << c.min << ", max "
     << c.max << "]\n"
     << "* time: " << std::fixed << std::setprecision(1) << seconds << " s (blocks " << d.seconds_streets << ", scans "
     << d.seconds_scans << ", pairs " << d.seconds_pairs << ")\n\n"
     << std::defaultfloat << std::setprecision(6) << "## Blocks\n\n"
     << "| block | loop (m) | lane offset (m) | slope x, y | buildings | parked cars | trees | poles | moving cars |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  for (const synth::Street& s : d.streets) {
    char line[256];
    std::snprintf(line, sizeof(line), "| scene_%03d | %.1f x %.1f | %.2f | %.3f, %.3f | %d | %d | %d | %d | %zu |\n",
                  s.scene.index, s.length, s.width, s.lane_offset, s.slope_x, s.slope_y, s.buildings, s.parked_cars,
                  s.trees, s.poles, s.moving.size());
    md << line;
  }
  md << "\n## Distance histogram\n\n| bin (m) | pairs | candidates |\n|---|---|---|\n";
  for (std::size_t b = 0; b + 1 < d.bin_edges.size(); ++b)
    md << "| [" << d.bin_edges[b] << ", " << d.bin_edges[b + 1] << ") | " << d.pairs_per_bin[b] << " | "
       << d.candidates_per_bin[b] << " |\n";
  md << "\n## Conventions\n\n"
     << "* Units: metres. `scene_XXX` is a block, `frag_YYY` the YYY-th candidate scan of its drive (every "
     << st.scan_spacing
     << " m), in the sensor frame (x forward, y left, z up); the `.info.txt` pose is sensor -> "
        "world at mid-sweep.\n"
     << "* `pairs.txt`: `src tgt` then the row-major 4x4 `T` with `p_tgt = T * p_src`, from the exact mid-sweep "
        "poses.\n"
     << "* `overlaps.txt`: share of src points within " << st.overlap_threshold << " m of a tgt point after `T`.\n"
     << "* `distances.txt`: per pair, metres between the two sensor positions and 1 when the scans come from "
        "different laps (a revisit, mostly in the opposite direction).\n";
  if (!d.warnings.empty()) {
    md << "\n## Warnings\n\n";
    for (const std::string& w : d.warnings)
      md << "* " << w << "\n";
  }
  if (!md || !dist)
    throw std::runtime_error("cannot write PROVENANCE.md or distances.txt in '" + o.out + "'");
}

/// The --streets mode.
void runStreets(const Options& o, const std::string& command)
{
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(!o.quiet);
  const synth::StreetScanDataset d = synth::generateStreetScans(o.street_params, o.seed, std::ref(progress));
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writeFragmentsAndPairs(o, d.scans, d.pairs, d.streets.size());
  writeStreetProvenance(o, d, command, seconds);
  for (const std::string& w : d.warnings)
    std::cerr << "pcl_dgr_synth: warning: " << w << "\n";
  if (o.json) {
    const CountStats c = viewCounts(d.scans);
    std::ostringstream j;
    j << std::setprecision(6) << "{\"generator\":\"pcl_dgr::synth\",\"version\":\"" << synth::kGeneratorVersion
      << "\",\"mode\":\"streets\",\"street_version\":\"" << synth::kStreetScanVersion << "\",\"out\":\""
      << jsonEscape(o.out) << "\",\"seed\":" << o.seed << ",\"lidar\":\"" << o.street_params.lidar.name
      << "\",\"blocks\":" << d.streets.size() << ",\"scans\":" << d.scans.size() << ",\"pairs\":" << d.pairs.size()
      << ",\"points_per_scan\":{\"min\":" << c.min << ",\"median\":" << c.median << ",\"max\":" << c.max
      << "},\"seconds\":{\"total\":" << seconds << ",\"blocks\":" << d.seconds_streets
      << ",\"scans\":" << d.seconds_scans << ",\"pairs\":" << d.seconds_pairs << "},\"warnings\":[";
    for (std::size_t w = 0; w < d.warnings.size(); ++w)
      j << (w ? "," : "") << "\"" << jsonEscape(d.warnings[w]) << "\"";
    j << "]}";
    std::cout << j.str() << std::endl;
  } else
    std::cerr << "pcl_dgr_synth: " << d.streets.size() << " blocks, " << d.scans.size() << " scans, " << d.pairs.size()
              << " pairs in " << std::fixed << std::setprecision(1) << seconds << " s -> " << o.out << "\n";
}

/// The --streets --sequence mode: one drive per block, each written as soon as it is made.
void runStreetSequences(const Options& o, const std::string& command)
{
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(!o.quiet);
  const synth::StreetDriveParams& dr = o.drive_params;
  struct DriveSummary {
    int block = 0, keyframes = 0, pairs = 0, revisits = 0;
    double length = 0, loop_length = 0, seconds = 0;
    CountStats points;
  };
  std::vector<DriveSummary> drives;
  for (int b = 0; b < dr.base.num_streets; ++b) {
    const auto t_block = std::chrono::steady_clock::now();
    const std::string label = "block " + std::to_string(b + 1) + "/" + std::to_string(dr.base.num_streets) + " ";
    const synth::StreetDrive drive =
        synth::generateStreetDrive(dr, o.seed, b, [&](const std::string& stage, std::size_t done, std::size_t total) {
          progress(label + stage, done, total);
        });
    char name[32];
    std::snprintf(name, sizeof(name), "scene_%03d", b);
    const fs::path dir = fs::path(o.out) / name;
    fs::create_directories(dir);
    const int n = static_cast<int>(drive.scans.size());
    std::string list;
    std::vector<pcl_dgr::io::GtLogEntry> trajectory, pairs, odometry;
    std::ostringstream overlaps, revisits;
    overlaps << std::setprecision(6);
    for (const synth::Fragment& f : drive.scans) {
      const std::string ply = "cloud_bin_" + std::to_string(f.index) + ".ply";
      writePly(dir / ply, f.points);
      list += ply + "\n";
      trajectory.push_back({f.index, f.index, n, synth::relativeTransform(f, drive.scans.front())});
    }
    DriveSummary s;
    for (std::size_t e = 0; e < drive.pairs.size(); ++e) {
      const synth::FragmentPair& p = drive.pairs[e];
      pairs.push_back({p.target, p.source, n, p.transform});
      overlaps << p.target << "," << p.source << "," << p.overlap << "\n";
      revisits << p.target << " " << p.source << " " << drive.revisit[e] << "\n";
      s.revisits += drive.revisit[e];
    }
    for (int k = 0; k + 1 < n; ++k)
      odometry.push_back({k, k + 1, n, drive.odometry[static_cast<std::size_t>(k)]});
    writeText(dir / "fragments.txt", list);
    writeText(dir / "gt_overlap.log", overlaps.str());
    writeText(dir / "revisits.txt", revisits.str());
    pcl_dgr::io::writeGtLog((dir / "trajectory.log").string(), trajectory);
    pcl_dgr::io::writeGtLog((dir / "gt.log").string(), pairs);
    pcl_dgr::io::writeGtLog((dir / "odometry.log").string(), odometry);
    s.block = b;
    s.keyframes = n;
    s.pairs = static_cast<int>(drive.pairs.size());
    s.length = drive.length;
    s.loop_length = synth::loopLength(drive.street);
    s.points = viewCounts(drive.scans);
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_block).count();
    drives.push_back(s);
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::ofstream md(fs::path(o.out) / "PROVENANCE.md");
  const synth::StreetScanParams& st = dr.base;
  md << "# Synthetic street drives (pcl_dgr_synth --streets --sequence)\n\n"
     << "**What this is.** The city blocks of `pcl_dgr_synth --streets` (same seed, same blocks), each driven around "
        "twice, the second lap in the opposite direction in the other lane, scanned by a virtual "
     << st.lidar.name << " every " << st.scan_spacing
     << " m: a keyframe sequence whose second half revisits the first (loop closures), with exact poses and an "
        "odometry that drifts (each step's true motion times an independent error: translation "
     << dr.odometry_translation_noise << " x the step per axis, heading " << dr.odometry_rotation_noise_deg
     << " deg per metre, roll and pitch a fifth of that). Nothing here is real sensor data. See "
        "docs/synthetic_data.md, \"Streets\".\n\n"
     << "* generator: pcl_dgr::synth " << synth::kGeneratorVersion << ", streets " << synth::kStreetScanVersion << "\n"
     << "* command: `" << command << "`\n"
     << "* seed: " << o.seed << " (the same seed and parameters reproduce every file bit for bit, whatever --threads)\n"
     << "* time: " << std::fixed << std::setprecision(1) << seconds << " s\n\n"
     << std::defaultfloat << std::setprecision(6)
     << "| block | keyframes | driven (m) | loop (m) | gt.log pairs (within " << dr.pair_max_distance
     << " m) | of them across laps | points per keyframe (median) |\n|---|---|---|---|---|---|---|\n";
  for (const DriveSummary& s : drives)
    md << "| scene_" << std::setw(3) << std::setfill('0') << s.block << std::setfill(' ') << " | " << s.keyframes
       << " | " << std::fixed << std::setprecision(1) << s.length << " | " << s.loop_length << std::defaultfloat
       << std::setprecision(6) << " | " << s.pairs << " | " << s.revisits << " | " << s.points.median << " |\n";
  md << "\n## Conventions\n\n"
     << "* `trajectory.log`: pose of keyframe k in the frame of keyframe 0 (`p_0 = P_k p_k`).\n"
     << "* `gt.log`: `i j n` then `T_ij` with `p_i = T_ij p_j` (3DMatch). `odometry.log`: the same for (k, k + 1), "
        "with the drift.\n"
     << "* `gt_overlap.log`: `i,j,overlap`, the share of the points of j within " << st.overlap_threshold
     << " m of fragment i after `T_ij`.\n";
  if (!md)
    throw std::runtime_error("cannot write PROVENANCE.md in '" + o.out + "'");
  if (o.json) {
    std::ostringstream j;
    j << std::setprecision(6) << "{\"generator\":\"pcl_dgr::synth\",\"version\":\"" << synth::kGeneratorVersion
      << "\",\"mode\":\"street_sequence\",\"street_version\":\"" << synth::kStreetScanVersion << "\",\"out\":\""
      << jsonEscape(o.out) << "\",\"seed\":" << o.seed << ",\"lidar\":\"" << st.lidar.name << "\",\"drives\":[";
    for (std::size_t k = 0; k < drives.size(); ++k) {
      const DriveSummary& s = drives[k];
      j << (k ? "," : "") << "{\"block\":" << s.block << ",\"keyframes\":" << s.keyframes
        << ",\"length_m\":" << s.length << ",\"pairs\":" << s.pairs << ",\"revisits\":" << s.revisits
        << ",\"points_median\":" << s.points.median << ",\"seconds\":" << s.seconds << "}";
    }
    j << "],\"seconds\":" << seconds << "}";
    std::cout << j.str() << std::endl;
  } else {
    int keyframes = 0, revisits = 0;
    for (const DriveSummary& s : drives) {
      keyframes += s.keyframes;
      revisits += s.revisits;
    }
    std::cerr << "pcl_dgr_synth: " << drives.size() << " drives, " << keyframes << " keyframes, " << revisits
              << " gt.log pairs across laps, in " << std::fixed << std::setprecision(1) << seconds << " s -> " << o.out
              << "\n";
  }
}

/// The --sequence mode: one room after the other, each written as soon as it is made, so that
/// only one room's fragments are in memory.
void runSequences(const Options& o, const std::string& command)
{
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(!o.quiet);
  std::vector<RoomSummary> rooms;
  std::vector<std::string> warnings;
  const int n = o.params.num_scenes;
  for (int s = 0; s < n; ++s) {
    const auto t_room = std::chrono::steady_clock::now();
    const std::string room = "scene " + std::to_string(s + 1) + "/" + std::to_string(n) + " ";
    const synth::Sequence seq = synth::generateSequence(
        o.sequence_params, o.seed, s,
        [&](const std::string& stage, std::size_t done, std::size_t total) { progress(room + stage, done, total); });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_room).count();
    rooms.push_back(writeSequence(o.out, seq, seconds));
    warnings.insert(warnings.end(), seq.warnings.begin(), seq.warnings.end());
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writeSequenceProvenance(o, rooms, warnings, command, seconds);
  for (const std::string& w : warnings)
    std::cerr << "pcl_dgr_synth: warning: " << w << "\n";
  if (o.json)
    printSequenceJson(o, rooms, warnings, seconds);
  else {
    std::size_t pairs = 0;
    int closures = 0;
    for (const RoomSummary& r : rooms) {
      pairs += r.pairs;
      closures += r.loop_closures;
    }
    std::cerr << "pcl_dgr_synth: " << rooms.size() << " sequences of " << o.sequence_params.fragments << " fragments, "
              << pairs << " gt.log pairs (" << closures << " loop closures) in " << std::fixed << std::setprecision(1)
              << seconds << " s -> " << o.out << "\n";
  }
}

} // namespace

int main(int argc, char** argv)
{
  return pcl_dgr_cli::runMain("pcl_dgr_synth", argc, argv, [&]() {
    const pcl_dgr_cli::Args args(argc, argv, {"help", "no-noise", "sequence", "objects", "streets", "json", "quiet"},
                                 {"out",
                                  "seed",
                                  "scenes",
                                  "pairs",
                                  "unrelated",
                                  "min-overlap",
                                  "max-overlap",
                                  "bin-width",
                                  "overlap-threshold",
                                  "frames-per-fragment",
                                  "fragments-per-scene",
                                  "voxel",
                                  "fusion",
                                  "width",
                                  "height",
                                  "max-points",
                                  "threads",
                                  "views",
                                  "min-size",
                                  "max-size",
                                  "frames-per-view",
                                  "clutter",
                                  "fragments-per-sequence",
                                  "loops",
                                  "pair-overlap",
                                  "lidar",
                                  "min-distance",
                                  "max-distance",
                                  "revisit-share",
                                  "moving-cars",
                                  "scan-spacing",
                                  "pair-distance",
                                  "odometry-noise",
                                  "odometry-rotation-noise"});
    if (args.has("help")) {
      std::cout << kUsage;
      return int{pcl_dgr_cli::kOk};
    }
    const Options o = parse(args);
    std::string command = "pcl_dgr_synth";
    for (int i = 1; i < argc; ++i)
      command += std::string(" ") + argv[i];
    fs::create_directories(o.out);
    if (o.streets && o.sequence) {
      runStreetSequences(o, command);
      return int{pcl_dgr_cli::kOk};
    }
    if (o.sequence) {
      runSequences(o, command);
      return int{pcl_dgr_cli::kOk};
    }
    if (o.streets) {
      runStreets(o, command);
      return int{pcl_dgr_cli::kOk};
    }
    if (o.objects) {
      runObjects(o, command);
      return int{pcl_dgr_cli::kOk};
    }
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress(!o.quiet);
    const synth::Dataset d = synth::generateDataset(o.params, o.seed, std::ref(progress));
    progress.finish();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    writeOutputs(o, d, command, seconds);
    for (const std::string& w : d.warnings)
      std::cerr << "pcl_dgr_synth: warning: " << w << "\n";
    if (o.json)
      printJson(o, d, seconds);
    else
      std::cerr << "pcl_dgr_synth: " << d.fragments.size() << " fragments, " << d.pairs.size() << " pairs in "
                << std::fixed << std::setprecision(1) << seconds << " s -> " << o.out << "\n";
    return int{pcl_dgr_cli::kOk};
  });
}
