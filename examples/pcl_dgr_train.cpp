// pcl_dgr_train: trains the 6D inlier network of DGR on CPU and writes a model file.
#include "common/cli.h"

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/train/correspondence_dataset.h>
#include <pcl_dgr/train/feature_trainer.h>
#include <pcl_dgr/train/trainer.h>
#include <pcl_dgr/version.h>

#include <pcl/console/print.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl_dgr_cli;
namespace fs = std::filesystem;
namespace train = pcl_dgr::train;

namespace {

const char* kUsage = R"(Usage: pcl_dgr_train --out DIR [data] [training options]
       pcl_dgr_train --features fcgf --out DIR [data] [training options]

Trains the 6D inlier network on putative FPFH correspondences built by the inference front end
(voxel size, FPFH radii, nearest neighbour), with the reference's losses (BCE + weighted
Procrustes) and augmentation (whole-sphere rotations, random scale), and writes DIR/model.pdgr.

With --features fcgf it trains the FCGF descriptor network instead (a 3D ResUNet, 32-d normalised
output) with the hardest-contrastive loss on pairs of overlapping clouds, each cloud turned over
the whole sphere and both scaled by 0.8-1.2 every step; its data are --synthetic-pairs (overlap
above 30 %) and --pairs, its validation --validation-pairs (feature-match recall at 10 cm / 5 %).

Training data (any combination; at least one):
  --synthetic-pairs N     generate N synthetic indoor pairs (overlap 10-90 %) in memory
  --synthetic-scenes N    rooms for them (default 20)
  --synthetic-seed S      seed of the synthetic data (default 1)
  --pairs FILE            a pair list (pairs.txt format); repeatable
  --pairs-scale X         multiply the clouds of the --pairs by X (e.g. 20 for the bunny), or 'auto':
                          each pair by --voxel / the voxel the inference reads off it, so that objects
                          and streets train as the pipeline will voxelise them
  --3dmatch DIR --gt-log FILE   a 3DMatch-style folder (fragments + gt.log)
  --scan-crops FILE:N     N pairs of overlapping crops of one real scan; repeatable
  --cache FILE            reuse (or create) a cache of the training correspondences
Validation (reported each epoch, never trained on):
  --validation-pairs FILE     pair list, e.g. ../shared/data/3dmatch/pairs.txt (repeatable; scaled as
                              --pairs-scale auto scales the training pairs)
  --validation-rotations K    K seeded random rotations of each validation source (default 3)
  --validation-synthetic N    N held-out synthetic pairs from other rooms (seed + 1000)
  --validation-cache FILE     reuse (or create) a cache of those held-out synthetic pairs
Training:
  --preset NAME           network: small (default, the shipped model's), compact or exact (ResUNetBN2C);
                          with --features fcgf: default (BN2C at half width on the finer levels, conv1 5)
                          or exact (ResUNetBN2C, conv1 7)
  --architecture TEXT     a custom network, as ResUNetConfig::toString() writes it (overrides --preset)
  --epochs E              (default 10)
  --steps-per-epoch N     optimiser steps per epoch (default: one pass; fcgf: 100)
  --batch B               pairs per optimiser step (default 4; fcgf: 2)
  --optimizer NAME        sgd (reference: momentum 0.8, weight decay 1e-4) or adam
  --lr X                  learning rate (default 0.1 for sgd, 1e-3 for adam)
  --lr-decay G            per-epoch decay (default 0.99)
  --balanced-bce          average the class means (default: the reference's plain BCE)
  --procrustes-weight W   weight of the Procrustes loss (default 1)
  --max-correspondences N random subset per pair and step (default 6000; 0: all)
  --bn-recalibration N    average BN statistics over N training pairs after each epoch (default 200, fcgf 100; 0: off)
  --voxel METRES          voxel size (default 0.05)
  --features NAME         what is trained: inlier (default, the 6D network) or fcgf (descriptors)
  --positives N           fcgf: positive voxel pairs per cloud pair and step (default 1024)
  --front-end NAME        the preset whose front end builds the correspondences: indoor (default) or
                          outdoor (DGRParameters::outdoor(): the dominant plane kept out of matching)
  --seed S                seed of initialisation, order and augmentation (default 0)
  --threads N             OpenMP threads (default: all)
  --resume                continue from DIR/checkpoint.*
  --init MODEL            start from a trained model's weights (fine-tuning; same architecture)
  --json                  print the final summary as JSON
  --quiet                 no progress bars
  --version               print the version
  -h, --help              this help
Outputs in DIR: model.pdgr (final), checkpoint.pdgr/.state (after every epoch), training_log.csv.
Exit status: 0 trained, 1 runtime error, 2 usage error.
)";

double seconds(std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string fixed(double v, int digits)
{
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// --architecture TEXT, as ResUNetConfig::toString() writes it.
pcl_dgr::sparse::ResUNetConfig architectureOption(const Args& args)
{
  try {
    pcl_dgr::sparse::ResUNetConfig c = pcl_dgr::sparse::ResUNetConfig::fromString(args.get("architecture"));
    c.validate();
    return c;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--architecture: ") + e.what());
  }
}

int trainFeatures(const Args& args, int argc, char** argv, const fs::path& out_dir, bool quiet)
{
  const auto t_start = std::chrono::steady_clock::now();
  for (const char* inlier_only :
       {"cache", "validation-cache", "3dmatch", "scan-crops", "resume", "init", "balanced-bce", "procrustes-weight",
        "max-correspondences", "front-end", "validation-synthetic", "pairs-scale"})
    if (args.has(inlier_only))
      throw UsageError(std::string("--") + inlier_only +
                       " trains the inlier network; it does not apply to --features fcgf");
  train::FeatureTrainOptions opt;
  opt.voxel_size = args.getDouble("voxel", 0.05);
  if (args.has("preset")) {
    const std::string preset = args.get("preset");
    if (preset == "exact")
      opt.architecture = pcl_dgr::sparse::ResUNetConfig::exactResUNetBN2C(3, 1, 32, 7);
    else if (preset != "default")
      throw UsageError("--features fcgf: --preset must be 'default' or 'exact' (ResUNetBN2C, conv1 7)");
  }
  if (args.has("architecture"))
    opt.architecture = architectureOption(args);
  opt.epochs = static_cast<int>(args.getInt("epochs", 10));
  opt.steps_per_epoch = static_cast<int>(args.getInt("steps-per-epoch", 100));
  opt.batch_size = static_cast<int>(args.getInt("batch", 2));
  opt.optimizer = args.get("optimizer", "sgd");
  opt.learning_rate = args.getDouble("lr", opt.optimizer == "adam" ? 1e-3 : 0.1);
  opt.learning_rate_decay = args.getDouble("lr-decay", 0.99);
  opt.seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
  opt.batch_norm_recalibration = static_cast<int>(args.getInt("bn-recalibration", 100));
  opt.positives_per_pair = static_cast<int>(args.getInt("positives", 1024));
  if (opt.epochs < 1 || opt.batch_size < 1 || opt.steps_per_epoch < 1 || opt.positives_per_pair < 1)
    throw UsageError("--epochs, --steps-per-epoch, --batch and --positives must be positive");
  if (!(opt.voxel_size > 0.0))
    throw UsageError("--voxel must be positive");
  // Clouds are thinned once to a quarter voxel: each step re-voxelises them after its rotation.
  const double thinning = opt.voxel_size / 4;

  std::vector<train::FeaturePair> training;
  std::vector<std::string> sources;
  const int synth_pairs = static_cast<int>(args.getInt("synthetic-pairs", 0));
  if (synth_pairs > 0) {
    const std::uint64_t synth_seed = static_cast<std::uint64_t>(args.getInt("synthetic-seed", 1));
    pcl_dgr::synth::DatasetParams sp;
    sp.num_pairs = synth_pairs;
    sp.num_scenes = static_cast<int>(args.getInt("synthetic-scenes", 20));
    sp.min_overlap = 0.3;
    ProgressBar bar(1, "synthetic data", !quiet);
    const pcl_dgr::synth::Dataset data = pcl_dgr::synth::generateDataset(
        sp, synth_seed, [&](const std::string& stage, std::size_t done, std::size_t total) {
          if (stage == "fragments")
            bar.update(0, stage + " " + std::to_string(done) + "/" + std::to_string(total));
        });
    bar.finish();
    auto pairs = train::featurePairsFromSynthetic(data, 0.3, thinning);
    training.insert(training.end(), pairs.begin(), pairs.end());
    sources.push_back("synthetic " + std::to_string(pairs.size()) + " pairs / " + std::to_string(sp.num_scenes) +
                      " scenes, seed " + std::to_string(synth_seed));
  }
  for (const auto& f : allValues(argc, argv, "pairs")) {
    auto pairs = train::loadFeaturePairs(pcl_dgr::io::readPairList(f), thinning);
    training.insert(training.end(), pairs.begin(), pairs.end());
    sources.push_back(f);
  }
  if (training.empty())
    throw UsageError("no training data: give --synthetic-pairs or --pairs");
  std::vector<train::FeaturePair> validation;
  for (const auto& f : allValues(argc, argv, "validation-pairs")) {
    auto pairs = train::loadFeaturePairs(pcl_dgr::io::readPairList(f), 0.0);
    validation.insert(validation.end(), pairs.begin(), pairs.end());
  }
  std::cerr << "training pairs: " << training.size() << ", validation: " << validation.size() << "\n"
            << "network: " << opt.architecture.toString() << " (" << opt.architecture.parameterCount()
            << " parameters)\n";

  train::FeatureTrainer trainer(opt, std::move(training));
  trainer.initialise();
  std::ofstream log(out_dir / "training_log.csv");
  log << "epoch,lr,steps,loss,positive,negative,seconds,val_inlier_ratio,val_feature_match_recall,val_seconds_per_"
         "cloud\n";
  train::FeatureEvaluation last;
  while (trainer.completedEpochs() < opt.epochs) {
    ProgressBar bar(static_cast<std::size_t>(opt.steps_per_epoch),
                    "epoch " + std::to_string(trainer.completedEpochs() + 1) + "/" + std::to_string(opt.epochs),
                    !quiet);
    const train::FeatureEpochReport r = trainer.runEpoch(validation, [&](int s, int, double loss) {
      bar.update(static_cast<std::size_t>(s), "loss " + fixed(loss, 4));
    });
    bar.finish();
    last = r.validation;
    std::cerr << "epoch " << r.epoch << ": loss " << fixed(r.loss, 4) << " (positive " << fixed(r.positive, 4)
              << ", negative " << fixed(r.negative, 4) << "), lr " << r.learning_rate << ", " << fixed(r.seconds, 0)
              << " s";
    if (r.validation.pairs)
      std::cerr << " | val: inlier ratio " << fixed(100 * r.validation.mean_inlier_ratio, 1) << " %, FMR "
                << fixed(100 * r.validation.feature_match_recall, 1) << " %, "
                << fixed(1000 * r.validation.seconds_per_cloud, 1) << " ms per cloud";
    std::cerr << "\n";
    log << r.epoch << ',' << r.learning_rate << ',' << r.steps << ',' << r.loss << ',' << r.positive << ','
        << r.negative << ',' << r.seconds << ',' << r.validation.mean_inlier_ratio << ','
        << r.validation.feature_match_recall << ',' << r.validation.seconds_per_cloud << '\n';
    log.flush();
    trainer.saveModel((out_dir / "checkpoint.pdgr").string(),
                      {{"features", "fcgf"}, {"checkpoint_epoch", std::to_string(r.epoch)}});
  }
  std::ostringstream sources_text;
  for (std::size_t i = 0; i < sources.size(); ++i)
    sources_text << (i ? "; " : "") << sources[i];
  const double total = seconds(t_start);
  const std::string model_path = (out_dir / "model.pdgr").string();
  trainer.saveModel(model_path, {{"features", "fcgf"},
                                 {"pcl_dgr_version", pcl_dgr::version()},
                                 {"data", sources_text.str()},
                                 {"epochs", std::to_string(opt.epochs)},
                                 {"steps_per_epoch", std::to_string(opt.steps_per_epoch)},
                                 {"batch_size", std::to_string(opt.batch_size)},
                                 {"optimizer", opt.optimizer},
                                 {"learning_rate", std::to_string(opt.learning_rate)},
                                 {"seed", std::to_string(opt.seed)},
                                 {"wall_seconds", fixed(total, 0)},
                                 {"validation_feature_match_recall", fixed(last.feature_match_recall, 4)},
                                 {"validation_inlier_ratio", fixed(last.mean_inlier_ratio, 4)}});
  if (args.has("json")) {
    JsonObject o;
    o.str("model", model_path).num("seconds", total).num("epochs", opt.epochs);
    o.num("validation_inlier_ratio", last.mean_inlier_ratio)
        .num("validation_feature_match_recall", last.feature_match_recall);
    std::cout << o.dump() << "\n";
  } else {
    std::cout << "wrote " << model_path << " after " << fixed(total / 60.0, 1) << " min\n";
  }
  return kOk;
}

} // namespace

int main(int argc, char** argv)
{
  return runMain("pcl_dgr_train", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help", "json", "quiet", "resume", "balanced-bce"},
                    {"out",
                     "synthetic-pairs",
                     "synthetic-scenes",
                     "synthetic-seed",
                     "pairs",
                     "pairs-scale",
                     "init",
                     "3dmatch",
                     "gt-log",
                     "scan-crops",
                     "cache",
                     "validation-pairs",
                     "validation-rotations",
                     "validation-synthetic",
                     "validation-cache",
                     "preset",
                     "architecture",
                     "epochs",
                     "steps-per-epoch",
                     "batch",
                     "optimizer",
                     "lr",
                     "lr-decay",
                     "procrustes-weight",
                     "max-correspondences",
                     "bn-recalibration",
                     "voxel",
                     "front-end",
                     "seed",
                     "threads",
                     "features",
                     "positives"});
    const bool quiet = args.has("quiet");
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (!args.has("out"))
      throw UsageError("--out DIR is required");
    const fs::path out_dir = args.get("out");
    fs::create_directories(out_dir);
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
#ifdef _OPENMP
    if (args.has("threads"))
      omp_set_num_threads(static_cast<int>(args.getInt("threads", 1)));
#endif
    const auto t_start = std::chrono::steady_clock::now();
    const std::string features = args.get("features", "inlier");
    if (features == "fcgf")
      return trainFeatures(args, argc, argv, out_dir, quiet);
    if (features != "inlier")
      throw UsageError("--features must be 'inlier' or 'fcgf'");

    train::TrainOptions opt;
    opt.voxel_size = args.getDouble("voxel", 0.05);
    const std::string preset = args.get("preset", "small");
    if (preset == "small")
      opt.architecture = pcl_dgr::sparse::ResUNetConfig::small();
    else if (preset == "compact")
      opt.architecture = pcl_dgr::sparse::ResUNetConfig::compact();
    else if (preset == "exact")
      opt.architecture = pcl_dgr::sparse::ResUNetConfig::exactResUNetBN2C(6, 1, 1, 3);
    else
      throw UsageError("--preset must be 'small', 'compact' or 'exact'");
    if (args.has("architecture"))
      opt.architecture = architectureOption(args);
    opt.epochs = static_cast<int>(args.getInt("epochs", 10));
    opt.steps_per_epoch = static_cast<int>(args.getInt("steps-per-epoch", 0));
    opt.batch_size = static_cast<int>(args.getInt("batch", 4));
    opt.optimizer = args.get("optimizer", "sgd");
    opt.learning_rate = args.getDouble("lr", opt.optimizer == "adam" ? 1e-3 : 0.1);
    opt.learning_rate_decay = args.getDouble("lr-decay", 0.99);
    opt.balanced_bce = args.has("balanced-bce");
    opt.procrustes_weight = args.getDouble("procrustes-weight", 1.0);
    opt.max_correspondences = static_cast<int>(args.getInt("max-correspondences", 6000));
    opt.seed = static_cast<std::uint64_t>(args.getInt("seed", 0));
    opt.batch_norm_recalibration = static_cast<int>(args.getInt("bn-recalibration", 200));
    if (opt.epochs < 1 || opt.batch_size < 1)
      throw UsageError("--epochs and --batch must be positive");

    const std::string front_end = args.get("front-end", "indoor");
    if (front_end != "indoor" && front_end != "outdoor")
      throw UsageError("--front-end must be 'indoor' or 'outdoor'");
    pcl_dgr::DGRParameters front = pcl_dgr::DGRParameters::preset(front_end);
    front.voxel_size = opt.voxel_size;
    const pcl_dgr::frontend::FrontEndOptions fe = front.frontEndOptions();

    // Training data.
    std::vector<train::CorrespondenceSet> training;
    std::vector<std::string> sources;
    const std::string cache = args.get("cache");
    if (!cache.empty() && fs::exists(cache)) {
      training = train::loadCorrespondenceSets(cache, fe.signature());
      sources.push_back("cache " + cache);
      std::cerr << "loaded " << training.size() << " training pairs from " << cache << "\n";
    } else {
      const std::uint64_t synth_seed = static_cast<std::uint64_t>(args.getInt("synthetic-seed", 1));
      const int synth_pairs = static_cast<int>(args.getInt("synthetic-pairs", 0));
      if (synth_pairs > 0) {
        pcl_dgr::synth::DatasetParams sp;
        sp.num_pairs = synth_pairs;
        sp.num_scenes = static_cast<int>(args.getInt("synthetic-scenes", 20));
        auto t = std::chrono::steady_clock::now();
        ProgressBar bar(1, "synthetic data", !quiet);
        const pcl_dgr::synth::Dataset data = pcl_dgr::synth::generateDataset(
            sp, synth_seed, [&](const std::string& stage, std::size_t done, std::size_t total) {
              if (stage == "fragments")
                bar.update(done * 1 / std::max<std::size_t>(total, 1),
                           stage + " " + std::to_string(done) + "/" + std::to_string(total));
            });
        bar.finish();
        std::cerr << "synthetic: " << data.fragments.size() << " fragments, " << data.pairs.size() << " pairs in "
                  << fixed(seconds(t), 1) << " s\n";
        t = std::chrono::steady_clock::now();
        ProgressBar fbar(data.pairs.size(), "front end (synthetic)", !quiet);
        auto sets = train::buildFromSynthetic(data, fe, [&](std::size_t d, std::size_t) { fbar.update(d); });
        fbar.finish();
        std::cerr << "front end on synthetic pairs: " << fixed(seconds(t), 1) << " s\n";
        training.insert(training.end(), sets.begin(), sets.end());
        sources.push_back("synthetic " + std::to_string(data.pairs.size()) + " pairs / " +
                          std::to_string(sp.num_scenes) + " scenes, seed " + std::to_string(synth_seed));
      }
      const bool auto_scale = args.get("pairs-scale") == "auto";
      const double scale = auto_scale ? train::kAutomaticScale : args.getDouble("pairs-scale", 1.0);
      if (!auto_scale && !(scale > 0.0))
        throw UsageError("--pairs-scale must be positive or 'auto'");
      for (const auto& f : allValues(argc, argv, "pairs")) {
        const auto list = pcl_dgr::io::readPairList(f);
        ProgressBar pbar(list.size(), "front end (" + f + ")", !quiet);
        auto sets = train::buildFromPairs(list, fe, scale, [&](std::size_t d, std::size_t) { pbar.update(d); });
        pbar.finish();
        training.insert(training.end(), sets.begin(), sets.end());
        sources.push_back(f + (auto_scale     ? " (scale read off each pair)"
                               : scale != 1.0 ? " (x" + fixed(scale, 2) + ")"
                                              : ""));
      }
      const auto dirs = allValues(argc, argv, "3dmatch"), logs = allValues(argc, argv, "gt-log");
      if (dirs.size() != logs.size())
        throw UsageError("every --3dmatch DIR needs its --gt-log FILE");
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        auto sets = train::buildFromPairs(pcl_dgr::io::read3DMatchBenchmark(dirs[i], logs[i], true), fe);
        training.insert(training.end(), sets.begin(), sets.end());
        sources.push_back(dirs[i]);
      }
      for (const auto& spec : allValues(argc, argv, "scan-crops")) {
        const auto colon = spec.rfind(':');
        if (colon == std::string::npos)
          throw UsageError("--scan-crops expects FILE:N");
        const int n = std::stoi(spec.substr(colon + 1));
        auto sets = train::buildFromScanCrops(spec.substr(0, colon), n, 4.0, fe, opt.seed + 7);
        training.insert(training.end(), sets.begin(), sets.end());
        sources.push_back(spec);
      }
      if (!cache.empty() && !training.empty())
        train::saveCorrespondenceSets(cache, training, fe.signature());
    }
    if (training.empty())
      throw UsageError("no training data: give --synthetic-pairs, --pairs, --3dmatch or --scan-crops");

    // Validation data.
    std::vector<train::CorrespondenceSet> validation;
    const int val_rotations = static_cast<int>(args.getInt("validation-rotations", 3));
    for (const auto& f : allValues(argc, argv, "validation-pairs")) {
      const double scale = args.get("pairs-scale") == "auto" ? train::kAutomaticScale : 1.0;
      auto sets = train::rotatedCopies(train::buildFromPairs(pcl_dgr::io::readPairList(f), fe, scale), val_rotations,
                                       1234, true);
      validation.insert(validation.end(), sets.begin(), sets.end());
    }
    std::vector<train::CorrespondenceSet> validation_synth;
    const std::string val_cache = args.get("validation-cache");
    if (!val_cache.empty() && fs::exists(val_cache)) {
      validation_synth = train::loadCorrespondenceSets(val_cache, fe.signature());
    } else if (args.getInt("validation-synthetic", 0) > 0) {
      pcl_dgr::synth::DatasetParams sp;
      sp.num_pairs = static_cast<int>(args.getInt("validation-synthetic", 0));
      sp.num_scenes = std::max(2, sp.num_pairs / 20);
      const auto data =
          pcl_dgr::synth::generateDataset(sp, static_cast<std::uint64_t>(args.getInt("synthetic-seed", 1)) + 1000);
      validation_synth = train::rotatedCopies(train::buildFromSynthetic(data, fe), 1, 4321, false);
      if (!val_cache.empty())
        train::saveCorrespondenceSets(val_cache, validation_synth, fe.signature());
    }

    double inliers = 0.0;
    for (const auto& s : training)
      inliers += s.inlierRatio(opt.inlier_radius_factor * opt.voxel_size);
    std::cerr << "training pairs: " << training.size() << " (mean inlier ratio "
              << fixed(100 * inliers / training.size(), 1) << " %), validation: " << validation.size() << " real, "
              << validation_synth.size() << " synthetic\n"
              << "network: " << opt.architecture.toString() << " (" << opt.architecture.parameterCount()
              << " parameters)\n";

    train::Trainer trainer(opt, std::move(training));
    const std::string ckpt = (out_dir / "checkpoint").string();
    if (args.has("resume") && args.has("init"))
      throw UsageError("use either --resume or --init, not both");
    if (args.has("init")) {
      trainer.initialiseFrom(args.get("init"));
      std::cerr << "starting from the weights of " << args.get("init") << "\n";
    } else if (args.has("resume")) {
      trainer.resume(ckpt);
      std::cerr << "resumed after epoch " << trainer.completedEpochs() << "\n";
    } else {
      trainer.initialise();
    }

    std::ofstream log(out_dir / "training_log.csv", args.has("resume") ? std::ios::app : std::ios::trunc);
    if (!args.has("resume"))
      log << "epoch,lr,steps,loss,bce,procrustes,procrustes_valid,seconds,val_bce,val_precision,val_recall,val_auc,"
             "val_procrustes_recall,val_dgr_path,synth_auc,synth_procrustes_recall\n";
    train::Evaluation last_val, last_synth;
    while (trainer.completedEpochs() < opt.epochs) {
      ProgressBar bar(1, "epoch " + std::to_string(trainer.completedEpochs() + 1) + "/" + std::to_string(opt.epochs),
                      !quiet);
      train::EpochReport r = trainer.runEpoch(validation, [&](int s, int steps, double loss) {
        bar.update(static_cast<std::size_t>(s) * 1 / std::max(steps, 1),
                   "step " + std::to_string(s) + "/" + std::to_string(steps) + " loss " + fixed(loss, 4));
      });
      bar.finish();
      const train::Evaluation synth =
          validation_synth.empty() ? train::Evaluation{} : trainer.evaluate(validation_synth);
      trainer.saveCheckpoint(ckpt);
      last_val = r.validation;
      last_synth = synth;
      std::cerr << "epoch " << r.epoch << ": loss " << fixed(r.loss, 4) << " (bce " << fixed(r.bce, 4)
                << ", procrustes " << fixed(r.procrustes, 3) << " on " << fixed(100 * r.procrustes_valid_fraction, 0)
                << " %), lr " << r.learning_rate << ", " << fixed(r.seconds, 0) << " s";
      if (r.validation.pairs)
        std::cerr << " | real val: AUC " << fixed(r.validation.classifier.auc, 3) << ", P/R@0.5 "
                  << fixed(r.validation.classifier.precision, 2) << "/" << fixed(r.validation.classifier.recall, 2)
                  << ", Procrustes recall " << fixed(100 * r.validation.procrustes_recall, 1) << " %, DGR path "
                  << fixed(100 * r.validation.dgr_path_fraction, 0) << " %";
      if (synth.pairs)
        std::cerr << " | synth val: AUC " << fixed(synth.classifier.auc, 3) << ", Procrustes recall "
                  << fixed(100 * synth.procrustes_recall, 1) << " %";
      std::cerr << "\n";
      log << r.epoch << ',' << r.learning_rate << ',' << r.steps << ',' << r.loss << ',' << r.bce << ',' << r.procrustes
          << ',' << r.procrustes_valid_fraction << ',' << r.seconds << ',' << r.validation.bce << ','
          << r.validation.classifier.precision << ',' << r.validation.classifier.recall << ','
          << r.validation.classifier.auc << ',' << r.validation.procrustes_recall << ','
          << r.validation.dgr_path_fraction << ',' << synth.classifier.auc << ',' << synth.procrustes_recall << '\n';
      log.flush();
    }

    std::ostringstream sources_text;
    for (std::size_t i = 0; i < sources.size(); ++i)
      sources_text << (i ? "; " : "") << sources[i];
    const double total = seconds(t_start);
    const std::vector<std::pair<std::string, std::string>> meta = {
        {"pcl_dgr_version", pcl_dgr::version()},
        {"data", sources_text.str()},
        {"epochs", std::to_string(opt.epochs)},
        {"optimizer", opt.optimizer},
        {"learning_rate", std::to_string(opt.learning_rate)},
        {"batch_size", std::to_string(opt.batch_size)},
        {"seed", std::to_string(opt.seed)},
        {"wall_seconds", fixed(total, 0)},
        {"validation_auc", fixed(last_val.classifier.auc, 4)},
        {"validation_procrustes_recall", fixed(last_val.procrustes_recall, 4)},
    };
    const std::string model_path = (out_dir / "model.pdgr").string();
    trainer.saveModel(model_path, meta);
    if (args.has("json")) {
      JsonObject o;
      o.str("model", model_path).num("seconds", total).num("epochs", opt.epochs);
      o.num("validation_auc", last_val.classifier.auc).num("validation_precision", last_val.classifier.precision);
      o.num("validation_recall", last_val.classifier.recall)
          .num("validation_procrustes_recall", last_val.procrustes_recall);
      o.num("synthetic_validation_auc", last_synth.classifier.auc);
      std::cout << o.dump() << "\n";
    } else {
      std::cout << "wrote " << model_path << " after " << fixed(total / 60.0, 1) << " min\n";
    }
    return kOk;
  });
}
