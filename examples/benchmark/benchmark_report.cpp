#include "benchmark/benchmark_report.h"

#include <pcl_dgr/train/classifier_metrics.h>
#include <pcl_dgr/train/confidence_calibration.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <thread>

namespace pcl_dgr_bench {

namespace {

double median(std::vector<double> v)
{
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v)
{
  double s = 0.0;
  for (double x : v)
    s += x;
  return v.empty() ? 0.0 : s / v.size();
}

} // namespace

std::vector<MethodSummary> summarise(const std::vector<ResultRow>& rows, const std::vector<std::string>& methods,
                                     const std::vector<std::string>& settings)
{
  std::vector<MethodSummary> out;
  for (std::size_t m = 0; m < methods.size(); ++m) {
    MethodSummary s;
    s.method = methods[m];
    s.settings = m < settings.size() ? settings[m] : "";
    std::vector<double> te_ok, re_ok, te_all, re_all, secs, totals;
    std::map<std::string, std::vector<double>> stages;
    std::vector<std::string> stage_order;
    pcl_dgr::train::ClassifierEvaluation pooled;
    double auc_sum = 0.0;
    ClassifierSummary& c = s.classifier;
    for (const auto& r : rows) {
      if (r.method != s.method)
        continue;
      if (!r.scores.empty()) {
        ++c.problems;
        pcl_dgr::train::ClassifierEvaluation single;
        single.add(r.scores, r.labels);
        auc_sum += single.evaluate(c.threshold).auc;
        pooled.add(r.scores, r.labels);
      }
      ++s.problems;
      s.successes += r.success ? 1 : 0;
      s.converged += r.converged ? 1 : 0;
      s.correct_not_converged += r.success && !r.converged ? 1 : 0;
      s.wrong_converged += !r.success && r.converged ? 1 : 0;
      s.dgr_path += r.path == "dgr" ? 1 : 0;
      s.safeguard_path += r.path == "safeguard" ? 1 : 0;
      s.unguided_safeguard += r.path == "safeguard" && r.unguided ? 1 : 0;
      if (r.success) {
        te_ok.push_back(r.te_m);
        re_ok.push_back(r.re_deg);
      }
      te_all.push_back(r.te_m);
      re_all.push_back(r.re_deg);
      secs.push_back(r.seconds);
      totals.push_back(r.seconds + r.feature_seconds);
      for (const auto& st : r.timings.stages) {
        if (!stages.count(st.first))
          stage_order.push_back(st.first);
        stages[st.first].push_back(st.second);
      }
    }
    if (c.problems > 0) {
      const pcl_dgr::train::ClassifierMetrics m = pooled.evaluate(c.threshold);
      c.mean_auc = auc_sum / c.problems;
      c.pooled_auc = m.auc;
      c.precision = m.precision;
      c.recall = m.recall;
      c.inlier_ratio = static_cast<double>(m.positives) / static_cast<double>(m.positives + m.negatives);
    }
    s.recall = s.problems ? static_cast<double>(s.successes) / s.problems : 0.0;
    s.precision_converged = s.converged ? static_cast<double>(s.converged - s.wrong_converged) / s.converged : 0.0;
    s.recall_converged = s.problems ? static_cast<double>(s.converged - s.wrong_converged) / s.problems : 0.0;
    s.mean_te_m = mean(te_ok);
    s.mean_re_deg = mean(re_ok);
    s.median_te_m = median(te_all);
    s.median_re_deg = median(re_all);
    s.median_seconds = median(secs);
    s.mean_seconds = mean(secs);
    s.median_total_seconds = median(totals);
    for (const auto& name : stage_order) {
      std::vector<double> v = stages[name];
      v.resize(static_cast<std::size_t>(s.problems), 0.0); // a stage that did not run took 0 s
      s.median_stage_seconds.add(name, median(v));
    }
    out.push_back(s);
  }
  return out;
}

void writeMarkdown(std::ostream& out, const std::vector<MethodSummary>& summaries, const SuccessCriteria& criteria,
                   const std::string& header)
{
  out << header;
  out << "Success: RE < " << criteria.max_rotation_deg << " deg and TE < ";
  if (criteria.max_translation_voxels > 0.0)
    out << criteria.max_translation_voxels << " working voxels of the pair (3DMatch's 0.3 m at 5 cm)";
  else
    out << criteria.max_translation_m << " m";
  out << ". TE and RE are means over successful pairs (the paper's protocol); medians are over all pairs. "
         "Times exclude the FPFH features, which every method shares and which are timed once per cloud; "
         "'incl. features' adds both clouds' feature time.\n\n";
  out << "| method | pairs | recall | TE (cm) | RE (deg) | median TE (cm) | median RE (deg) | median time (s) | mean "
         "time (s) "
         "| median time incl. features (s) | DGR / safeguard path (of which unguided) |\n";
  out << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  out << std::fixed;
  for (const auto& s : summaries) {
    out << "| " << s.method << " | " << s.problems << " | " << std::setprecision(1) << 100.0 * s.recall << " % | "
        << std::setprecision(2) << 100.0 * s.mean_te_m << " | " << s.mean_re_deg << " | " << 100.0 * s.median_te_m
        << " | " << s.median_re_deg << " | " << std::setprecision(3) << s.median_seconds << " | " << s.mean_seconds
        << " | " << s.median_total_seconds << " | ";
    if (s.dgr_path + s.safeguard_path > 0)
      out << s.dgr_path << " / " << s.safeguard_path << " (" << s.unguided_safeguard << ")";
    else
      out << "-";
    out << " |\n";
  }
  out << "\nWhat each method reported: converged poses, the share of them that are right (precision), right "
         "poses among all problems with the method's own convergence flag respected, right poses it did not "
         "trust, and wrong poses it reported as converged:\n\n| method | pairs | recall | converged | precision among "
         "converged | right and converged | right, not converged | wrong, converged "
         "|\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : summaries)
    out << "| " << s.method << " | " << s.problems << " | " << std::setprecision(1) << 100.0 * s.recall << " % | "
        << s.converged << " | " << 100.0 * s.precision_converged << " % | " << 100.0 * s.recall_converged << " % | "
        << s.correct_not_converged << " | " << s.wrong_converged << " |\n";
  out << "\nMedian time per stage (s):\n\n| method | stages |\n|---|---|\n";
  for (const auto& s : summaries) {
    out << "| " << s.method << " | ";
    bool first = true;
    for (const auto& st : s.median_stage_seconds.stages) {
      out << (first ? "" : ", ") << st.first << " " << std::setprecision(4) << st.second;
      first = false;
    }
    out << " |\n";
  }
  bool any_classifier = false;
  for (const auto& s : summaries)
    any_classifier = any_classifier || s.classifier.problems > 0;
  if (any_classifier) {
    out << "\nThe inlier network as a classifier (label: ||T* x - y|| < 4 voxels; scores phi(w), those below "
           "tau tie at 0):\n\n| method | pairs | inlier ratio | precision @ "
        << std::setprecision(2) << summaries.front().classifier.threshold << " | recall @ "
        << summaries.front().classifier.threshold
        << " | ROC AUC (pooled) | ROC AUC (mean per pair) |\n|---|---|---|---|---|---|---|\n";
    for (const auto& s : summaries) {
      const auto& c = s.classifier;
      if (c.problems == 0)
        continue;
      out << "| " << s.method << " | " << c.problems << " | " << std::setprecision(1) << 100.0 * c.inlier_ratio
          << " % | " << 100.0 * c.precision << " % | " << 100.0 * c.recall << " % | " << std::setprecision(3)
          << c.pooled_auc << " | " << c.mean_auc << " |\n";
    }
  }
  out << "\nSettings:\n\n";
  for (const auto& s : summaries)
    out << "- `" << s.method << "`: " << s.settings << "\n";
}

void writeCsv(std::ostream& out, const std::vector<ResultRow>& rows)
{
  std::vector<std::string> stage_names;
  for (const auto& r : rows)
    for (const auto& st : r.timings.stages)
      if (std::find(stage_names.begin(), stage_names.end(), st.first) == stage_names.end())
        stage_names.push_back(st.first);
  out << "pair,rotation,overlap,voxel_size,method,converged,success,path,unguided,voxels_across,re_deg,te_m,time_s,"
         "feature_time_s,"
         "total_time_s,source_points,target_points,correspondences,gt_inliers,pose_inliers,confidence";
  for (const char* n : pcl_dgr::core::ConfidenceFeatures::names())
    out << ",conf_" << n;
  for (const auto& n : stage_names)
    out << ",stage_" << n;
  out << "\n" << std::setprecision(9);
  for (const auto& r : rows) {
    out << r.pair << ',' << r.rotation << ',' << r.overlap << ',' << r.voxel_size << ',' << r.method << ','
        << (r.converged ? 1 : 0) << ',' << (r.success ? 1 : 0) << ',' << r.path << ',' << (r.unguided ? 1 : 0) << ','
        << r.voxels_across << ',' << r.re_deg << ',' << r.te_m << ',' << r.seconds << ',' << r.feature_seconds << ','
        << r.seconds + r.feature_seconds << ',' << r.source_points << ',' << r.target_points << ',' << r.correspondences
        << ',' << r.gt_inliers << ',' << r.pose_inliers << ',' << r.confidence;
    for (double v : r.confidence_features.values())
      out << ',' << v;
    for (const auto& n : stage_names)
      out << ',' << r.timings.get(n);
    out << "\n";
  }
}

pcl_dgr::core::ConfidenceModel fitConfidence(const std::vector<ResultRow>& rows, const std::string& method,
                                             std::ostream& out)
{
  std::vector<std::array<double, pcl_dgr::core::ConfidenceFeatures::kCount>> x;
  std::vector<char> y;
  for (const auto& r : rows) {
    if (r.method != method || r.confidence < 0.0)
      continue;
    pcl_dgr::core::ConfidenceFeatures f = r.confidence_features;
    f.voxels_across = 1.0; // log 0
    f.unweighted = 0.0;
    x.push_back(f.values());
    y.push_back(r.success ? 1 : 0);
  }
  const pcl_dgr::train::LogisticFit fit = pcl_dgr::train::fitLogistic(x, y, 1.0);
  pcl_dgr::core::ConfidenceModel model;
  for (int k = 0; k < pcl_dgr::core::ConfidenceFeatures::kCount; ++k)
    model.coefficients[static_cast<std::size_t>(k)] = fit.coefficients[static_cast<std::size_t>(k)];
  model.intercept = fit.intercept;
  out << "// " << method << ": " << x.size() << " problems, " << std::count(y.begin(), y.end(), 1)
      << " right; log-loss " << fit.log_loss << " after " << fit.iterations << " Newton steps\n// features:";
  for (const char* n : pcl_dgr::core::ConfidenceFeatures::names())
    out << ' ' << n;
  out << "\n" << model.toCode();
  return model;
}

std::string machineDescription()
{
  std::string model = "unknown CPU";
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  std::ostringstream s;
  s << model << ", " << std::thread::hardware_concurrency() << " hardware threads";
  return s.str();
}

} // namespace pcl_dgr_bench
