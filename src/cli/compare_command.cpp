#include "cli/compare_command.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <span>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "io/point_file.hpp"
#include "pipeline/bounds.hpp"
#include "pipeline/non_finite_match.hpp"
#include "pipeline/point_attributes.hpp"
#include "pipeline/point_files.hpp"
#include "util/error.hpp"

namespace probedeform {

namespace {

struct AttributeDifference {
  std::string name;
  double max_abs = 0.0;
  double relative = 0.0;  // max_abs over the attribute's largest magnitude in A
  bool differs = false;
  NonFiniteCounts non_finite;  // values NaN or infinite in one file and not alike in the other
};

nlohmann::json non_finite_json(const NonFiniteCounts& counts) {
  return {{"nan_only_in_a", counts.nan_only_in_a},
          {"nan_only_in_b", counts.nan_only_in_b},
          {"infinity_only_in_a", counts.infinity_only_in_a},
          {"infinity_only_in_b", counts.infinity_only_in_b},
          {"differing", counts.differing},
          {"alike", counts.alike}};
}

// For each point of A, its index in B: by id when both files have one, else by order.
// -1 for an id of A that B lacks.
std::vector<long> match_points(const io::PointFile& a, const io::PointFile& b, const std::string& b_path, bool& by_id) {
  const std::size_t n = a.point_count();
  std::vector<long> match(n, -1);
  by_id = a.has_attribute("id") && b.has_attribute("id");
  if (!by_id) {
    for (std::size_t i = 0; i < std::min(n, b.point_count()); ++i) match[i] = static_cast<long>(i);
    return match;
  }
  const std::vector<double> ids_b = b.read_scalar("id");
  std::unordered_map<double, long> index;
  index.reserve(ids_b.size());
  for (std::size_t j = 0; j < ids_b.size(); ++j) {
    if (!index.emplace(ids_b[j], static_cast<long>(j)).second) {
      throw InputError(b_path + ": attribute id: duplicate id " + std::to_string(static_cast<long long>(ids_b[j])) +
                       ", so points cannot be matched by id");
    }
  }
  const std::vector<double> ids_a = a.read_scalar("id");
  for (std::size_t i = 0; i < n; ++i) {
    const auto found = index.find(ids_a[i]);
    if (found != index.end()) match[i] = found->second;
  }
  return match;
}

}  // namespace

int run_compare(const std::string& a_path, const std::string& b_path, double tolerance, bool json, std::ostream& out) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance)) {
    throw InputError("--tolerance: expected a finite number >= 0");
  }
  const auto a = open_point_file(a_path);
  const auto b = open_point_file(b_path);
  bool by_id = false;
  const std::vector<long> match = match_points(*a, *b, b_path, by_id);
  const std::size_t unmatched = static_cast<std::size_t>(std::count(match.begin(), match.end(), -1L));

  const std::vector<double> pa = io::read_vec3(*a, kPositionNames), pb = io::read_vec3(*b, kPositionNames);
  const double diagonal = bounds_of(pa).diagonal();
  double max_difference = 0.0, sum = 0.0, sum_squares = 0.0;
  std::size_t matched = 0;
  NonFiniteCounts position_non_finite;
  for (std::size_t i = 0; i < match.size(); ++i) {
    if (match[i] < 0) continue;
    const std::size_t j = static_cast<std::size_t>(match[i]);
    unsigned flags = 0;
    const double d = point_distance(std::span(pa).subspan(3 * i, 3), std::span(pb).subspan(3 * j, 3), flags);
    if (position_non_finite.add(flags)) continue;  // counted, not measured
    max_difference = std::max(max_difference, d);
    sum += d;
    sum_squares += d * d;
    ++matched;
  }
  const double mean = matched ? sum / static_cast<double>(matched) : 0.0;
  const double rms = matched ? std::sqrt(sum_squares / static_cast<double>(matched)) : 0.0;
  const double scale = diagonal > 0.0 ? diagonal : 1.0;  // a single point: absolute

  // Attributes other than the position and the id.
  std::set<std::string> names_a, names_b, lists;
  for (const auto& info : a->attributes()) (info.is_list ? lists : names_a).insert(info.name);
  for (const auto& info : b->attributes()) (info.is_list ? lists : names_b).insert(info.name);
  for (const char* skip : {"x", "y", "z", "id"}) {
    names_a.erase(skip);
    names_b.erase(skip);
  }
  std::vector<std::string> only_a, only_b;
  std::set_difference(names_a.begin(), names_a.end(), names_b.begin(), names_b.end(), std::back_inserter(only_a));
  std::set_difference(names_b.begin(), names_b.end(), names_a.begin(), names_a.end(), std::back_inserter(only_b));
  std::vector<AttributeDifference> attributes;
  for (const std::string& name : names_a) {
    if (!names_b.count(name)) continue;
    const std::vector<double> va = a->read_scalar(name), vb = b->read_scalar(name);
    AttributeDifference d;
    d.name = name;
    double magnitude = 0.0;
    for (std::size_t i = 0; i < match.size(); ++i) {
      if (match[i] < 0) continue;
      const std::size_t j = static_cast<std::size_t>(match[i]);
      if (std::isfinite(va[i])) magnitude = std::max(magnitude, std::abs(va[i]));
      unsigned flags = 0;
      const double difference = point_distance(std::span(va).subspan(i, 1), std::span(vb).subspan(j, 1), flags);
      if (!d.non_finite.add(flags)) d.max_abs = std::max(d.max_abs, difference);
    }
    d.relative = magnitude > 0.0 ? d.max_abs / magnitude : d.max_abs;
    d.differs = d.relative > tolerance || d.non_finite.differing != 0;
    attributes.push_back(d);
  }

  const bool same_count = a->point_count() == b->point_count();
  const bool attributes_match =
      only_a.empty() && only_b.empty() &&
      std::none_of(attributes.begin(), attributes.end(), [](const auto& d) { return d.differs; });
  const bool match_ok = same_count && unmatched == 0 && max_difference / scale <= tolerance &&
                        position_non_finite.differing == 0 && attributes_match;

  if (json) {
    nlohmann::json report;
    report["a"] = a_path;
    report["b"] = b_path;
    report["points"] = {{"a", a->point_count()},
                        {"b", b->point_count()},
                        {"matched_by", by_id ? "id" : "order"},
                        {"unmatched", unmatched}};
    report["position"] = {{"max", max_difference},
                          {"rms", rms},
                          {"mean", mean},
                          {"diagonal", diagonal},
                          {"max_relative", max_difference / scale},
                          {"rms_relative", rms / scale},
                          {"mean_relative", mean / scale},
                          {"non_finite", non_finite_json(position_non_finite)}};
    report["attributes"] = nlohmann::json::array();
    for (const auto& d : attributes) {
      report["attributes"].push_back({{"name", d.name},
                                      {"max", d.max_abs},
                                      {"relative", d.relative},
                                      {"differs", d.differs},
                                      {"non_finite", non_finite_json(d.non_finite)}});
    }
    report["only_in_a"] = only_a;
    report["only_in_b"] = only_b;
    report["lists_not_compared"] = std::vector<std::string>(lists.begin(), lists.end());
    report["tolerance"] = tolerance;
    report["match"] = match_ok;
    // A path or an attribute name need not be UTF-8: such bytes print as U+FFFD rather than fail.
    out << report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    return match_ok ? 0 : 1;
  }
  out << "points: " << a->point_count() << " and " << b->point_count() << ", matched by " << (by_id ? "id" : "order");
  if (unmatched) out << ", " << unmatched << " of A unmatched in B";
  out << '\n';
  out << "position: max " << max_difference << ", rms " << rms << ", mean " << mean << "; relative to the diagonal "
      << diagonal << ": max " << max_difference / scale << ", rms " << rms / scale << ", mean " << mean / scale << '\n';
  if (position_non_finite.differing) out << "position: " << describe_differences(position_non_finite) << '\n';
  if (position_non_finite.alike) {
    out << "position: " << position_non_finite.alike << (position_non_finite.alike == 1 ? " point is" : " points are")
        << " NaN or infinite alike in both (equal)\n";
  }
  std::string differing, equal;
  for (const auto& d : attributes) {
    std::string why;
    if (d.non_finite.differing) why = describe_differences(d.non_finite);
    if (d.relative > tolerance) why += (why.empty() ? "max " : ", max ") + std::to_string(d.max_abs);
    (d.differs ? differing : equal) += " " + d.name + (d.differs ? " (" + why + ")" : "");
  }
  if (!differing.empty()) out << "attributes that differ:" << differing << '\n';
  if (!equal.empty()) out << "attributes within tolerance:" << equal << '\n';
  for (const auto& name : only_a) out << "only in " << a_path << ": " << name << '\n';
  for (const auto& name : only_b) out << "only in " << b_path << ": " << name << '\n';
  if (!lists.empty())
    out << "list attributes (not compared):" << [&] {
      std::string s;
      for (auto& l : lists) s += " " + l;
      return s;
    }() << '\n';
  out << (match_ok ? "match" : "MISMATCH") << " (tolerance " << tolerance << ")\n";
  return match_ok ? 0 : 1;
}

}  // namespace probedeform
