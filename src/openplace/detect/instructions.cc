#include "openplace/detect/instructions.h"

#include <map>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>

#include "openplace/util/atomic_file.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

void ReadFile(const std::filesystem::path& path, std::vector<Instruction>& out) {
  const std::string text = ReadFileToString(path, size_t(1) << 28);
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    Instruction item;
    item.source = where;
    try {
      const auto j = nlohmann::json::parse(line);
      item.text = j.at("instruction").get<std::string>();
      item.room_types = j.value("room_types", std::vector<std::string>{});
    } catch (const nlohmann::json::exception& e) {
      throw FileError(where, std::string("not an instruction object: ") + e.what());
    }
    if (item.text.find_first_not_of(" \t") == std::string::npos) throw FileError(where, "empty instruction");
    out.push_back(std::move(item));
  }
}

}  // namespace

std::vector<Instruction> ReadInstructions(const std::filesystem::path& path) {
  std::vector<Instruction> out;
  if (std::filesystem::is_directory(path)) {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(path)) {
      if (entry.path().extension() == ".jsonl") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) throw FileError(path.string(), "no .jsonl instruction files in this directory");
    for (const auto& f : files) ReadFile(f, out);
  } else {
    if (!std::filesystem::exists(path)) throw FileError(path.string(), "no such file");
    ReadFile(path, out);
  }
  return out;
}

std::vector<Instruction> SelectInstructions(const std::vector<Instruction>& bank, const std::string& split) {
  Require(split == "all" || split == "fit" || split == "test",
          "unknown instruction split '" + split + "' (all, fit or test)");
  if (split == "all") return bank;
  std::vector<Instruction> out;
  std::map<std::string, int> seen;  // instructions so far per file
  for (const Instruction& item : bank) {
    const std::string file = item.source.substr(0, item.source.rfind(':'));
    const bool test = ++seen[file] % 4 == 0;
    if (test == (split == "test")) out.push_back(item);
  }
  return out;
}

}  // namespace openplace
