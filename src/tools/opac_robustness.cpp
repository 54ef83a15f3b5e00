// opac_robustness: how robust checkpoints' policies are (deployment/robustness.hpp).
//
// usage: opac_robustness --out FILE.csv [--episodes N] [--threads N]
//                        [--axes mass,friction,latency,noise,push]
//                        [LABEL=]CHECKPOINT ...
//
// For each checkpoint: the paper's evaluation of its policy (its run's
// evaluation seeds, `episodes` episodes, default the run's own count) on
// its task, nominal and under each perturbation of the grid. One CSV row a
// checkpoint and perturbation: label, checkpoint, step, axis, value, mean,
// std, min, max, episodes, nominal_mean, fraction (mean / nominal_mean).
// Checkpoints with the same label are one group in the figure
// (scripts/plot_robustness.py); a label defaults to the checkpoint's
// folder. ./opac robustness runs this, then draws the figure.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "opac/deployment/policy_controller.hpp"
#include "opac/deployment/robustness.hpp"
#include "opac/util/settings.hpp"

namespace {

struct Options {
  std::string out;
  int episodes = 0;  // 0: the run's eval_episodes (20)
  int threads = 2;
  std::set<std::string> axes;
  std::vector<std::pair<std::string, std::string>> checkpoints;  // label, path
};

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "opac_robustness: " << why
            << "\nusage: opac_robustness --out FILE.csv [--episodes N] [--threads N] "
               "[--axes mass,friction,latency,noise,push] [LABEL=]CHECKPOINT ...\n";
  std::exit(2);
}

int positive(const std::string& flag, const std::string& text) {
  try {
    const long long v = opac::parse_setting_integer(text);
    if (v >= 1 && v <= 10000) return static_cast<int>(v);
  } catch (const opac::SettingParseError&) {
  }
  usage(flag + " takes a whole number from 1 to 10000, got '" + text + "'");
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--out") {
      o.out = value();
    } else if (a == "--episodes") {
      o.episodes = positive(a, value());
    } else if (a == "--threads") {
      o.threads = positive(a, value());
    } else if (a == "--axes") {
      std::stringstream in(value());
      for (std::string axis; std::getline(in, axis, ',');) {
        const auto& known = opac::perturbation_axes();
        if (std::find(known.begin(), known.end(), axis) == known.end()) {
          usage("unknown axis '" + axis + "' (mass, friction, latency, noise, push)");
        }
        o.axes.insert(axis);
      }
    } else if (a == "-h" || a == "--help") {
      usage("help");
    } else if (!a.empty() && a[0] == '-') {
      usage("unknown option '" + a + "'");
    } else {
      const auto eq = a.find('=');
      const std::string path = eq == std::string::npos ? a : a.substr(eq + 1);
      const std::string label =
          eq == std::string::npos ? std::filesystem::path(path).parent_path().string() : a.substr(0, eq);
      o.checkpoints.emplace_back(label.empty() ? "." : label, path);
    }
  }
  if (o.out.empty()) usage("--out is required");
  if (o.checkpoints.empty()) usage("give at least one checkpoint");
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    std::vector<opac::Perturbation> grid;
    for (const opac::Perturbation& p : opac::default_robustness_grid()) {
      if (p.axis == "nominal" || o.axes.empty() || o.axes.count(p.axis)) grid.push_back(p);
    }
    std::ostringstream csv;
    csv.precision(10);
    csv << "label,checkpoint,step,axis,value,mean,std,min,max,episodes,nominal_mean,fraction\n";
    for (const auto& [label, path] : o.checkpoints) {
      // Everything is read and checked before anything is written.
      opac::CheckpointPolicy cp = opac::read_checkpoint_policy(path);
      const int episodes = o.episodes > 0 ? o.episodes
                           : cp.evaluations.empty() ? 20
                                                    : static_cast<int>(cp.evaluations.back().returns.size());
      std::cerr << "opac_robustness: " << path << " (" << cp.task << ", " << cp.preset << ", step " << cp.step
                << "): " << grid.size() << " conditions x " << episodes << " episodes\n";
      const std::vector<opac::RobustnessRow> rows =
          opac::evaluate_robustness(cp.spec, *cp.policy, cp.run_seed, grid, episodes, o.threads);
      const double nominal = rows.front().result.mean;
      if (!cp.evaluations.empty() && cp.evaluations.back().step == cp.step) {
        std::cerr << "opac_robustness: nominal " << nominal << "; the run's own evaluation at step " << cp.step << ": "
                  << cp.evaluations.back().mean << "\n";
      }
      for (const std::string& axis : opac::perturbation_axes()) {
        if (!o.axes.empty() && !o.axes.count(axis)) continue;
        // Each axis's curve passes through the nominal row at its nominal value.
        std::vector<opac::RobustnessRow> line = {{{axis, opac::nominal_value(axis)}, rows.front().result}};
        for (const auto& r : rows)
          if (r.perturbation.axis == axis) line.push_back(r);
        std::sort(line.begin(), line.end(),
                  [](const auto& a, const auto& b) { return a.perturbation.value < b.perturbation.value; });
        for (const auto& r : line) {
          csv << csv_field(label) << ',' << csv_field(path) << ',' << cp.step << ',' << axis << ','
              << r.perturbation.value << ',' << r.result.mean << ',' << r.result.std << ',' << r.result.min << ','
              << r.result.max << ',' << r.result.returns.size() << ',' << nominal << ','
              << (nominal != 0 ? r.result.mean / nominal : 0.0) << '\n';
        }
      }
    }
    const std::string tmp = o.out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary);
      f << csv.str();
      if (!f.flush()) throw std::runtime_error("cannot write " + tmp);
    }
    std::filesystem::rename(tmp, o.out);
    std::cerr << "opac_robustness: wrote " << o.out << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "opac_robustness: error: " << e.what() << "\n";
    return 1;
  }
}
