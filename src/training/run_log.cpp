#include "opac/training/run_log.hpp"

#include <unistd.h>

#include <filesystem>
#include <limits>
#include <stdexcept>

namespace opac {
namespace {

void open_csv(std::ofstream& f, const std::string& path, const char* header) {
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  f.open(path, std::ios::app);
  if (!f) throw std::runtime_error("cannot open log file '" + path + "'");
  f.precision(10);
  if (fresh) f << header << '\n';
}

}  // namespace

double load_per_core() {
  std::ifstream in("/proc/loadavg");
  double load = 0;
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  if (!(in >> load) || cores < 1) return std::numeric_limits<double>::quiet_NaN();
  return load / static_cast<double>(cores);
}

void RunLog::open(const std::string& dir, const std::string& config_yaml, bool with_values) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream yaml(dir + "/config.yaml");
    yaml << config_yaml;
  }
  open_csv(eval_, dir + "/eval.csv", "step,mean,std,min,max,wall_s,load_per_core");
  open_csv(episodes_, dir + "/episodes.csv", "step,episode,return,length,terminal,wall_s");
  if (with_values) open_csv(values_, dir + "/values.csv", "step,estimate,return,bias,critic_std,alpha,entropy");
}

void RunLog::episode(int64_t step, int64_t episode, double ret, int length, bool terminal, double wall_s) {
  if (!episodes_.is_open()) return;
  episodes_ << step << ',' << episode << ',' << ret << ',' << length << ',' << (terminal ? 1 : 0) << ',' << wall_s
            << '\n';
  episodes_.flush();
}

void RunLog::evaluation(const EvaluationResult& result) {
  if (!eval_.is_open()) return;
  eval_ << result.step << ',' << result.mean << ',' << result.std << ',' << result.min << ',' << result.max << ','
        << result.wall_s << ',' << load_per_core() << '\n';
  eval_.flush();
}

void RunLog::values(const ValueRow& row) {
  if (!values_.is_open()) return;
  values_ << row.step << ',' << row.estimate << ',' << row.ret << ',' << row.bias << ',' << row.critic_std << ','
          << row.alpha << ',' << row.entropy << '\n';
  values_.flush();
}

}  // namespace opac
