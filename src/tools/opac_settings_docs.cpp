// opac_settings_docs: prints the docs' tables of settings, or writes them
// into the docs files between their markers (see opac/ros/settings_docs.hpp).
//
// usage: opac_settings_docs [NAME]                print one table (learner,
//                                                 trainer, sim, agent, policy)
//                                                 or all
//        opac_settings_docs --write PACKAGE_ROOT  rewrite the docs' tables
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "opac/ros/settings_docs.hpp"

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_tables(const std::string& root) {
  for (const auto& doc : opac::settings_docs()) {
    const std::string path = root + "/" + doc.file;
    const std::string before = read_file(path);
    const std::string after = opac::with_settings_table(before, doc.name, opac::settings_markdown(doc.name));
    if (after == before) continue;
    const std::string tmp = path + ".tmp";
    std::ofstream(tmp) << after;
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
    std::cout << "opac_settings_docs: wrote the " << doc.name << " table of " << doc.file << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string a = argc > 1 ? argv[1] : "";
    if (a == "--write") {
      if (argc != 3) throw std::invalid_argument("--write needs the package root");
      write_tables(argv[2]);
    } else if (argc == 2) {
      std::cout << opac::settings_markdown(a);
    } else if (argc == 1) {
      for (const auto& doc : opac::settings_docs()) std::cout << opac::settings_markdown(doc.name) << "\n";
    } else {
      throw std::invalid_argument("usage: opac_settings_docs [learner|trainer|sim|agent|policy] | "
                                  "--write PACKAGE_ROOT");
    }
  } catch (const std::exception& e) {
    std::cerr << "opac_settings_docs: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
