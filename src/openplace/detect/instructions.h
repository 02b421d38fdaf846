#pragma once
// Instruction banks: JSON Lines, one {"instruction": ..., "room_types": [...]}
// per line (data/instructions/*.jsonl).
#include <filesystem>
#include <string>
#include <vector>

namespace openplace {

struct Instruction {
  std::string text;
  std::vector<std::string> room_types;  // the room types that satisfy it
  std::string source;                   // file:line it came from
};

// A .jsonl file, or every .jsonl file of a directory in name order. Throws
// FileError naming the file and line of a bad entry (blank lines and lines
// starting with '#' are skipped).
std::vector<Instruction> ReadInstructions(const std::filesystem::path& path);

// A fixed split of a bank, so that fitting and evaluation use different
// instructions: "test" is every fourth instruction of each file (the 4th,
// 8th, ...), "fit" the others, "all" every one. Throws Error for another name.
std::vector<Instruction> SelectInstructions(const std::vector<Instruction>& bank, const std::string& split);

}  // namespace openplace
