#pragma once
// CLIP's byte-level BPE tokenizer (OpenAI's simple_tokenizer, which Hugging
// Face's CLIPTokenizer reproduces): HTML entities unescaped, whitespace
// collapsed, lower-cased; split by CLIP's pattern (contractions, runs of
// letters, single digits, runs of other symbols) with PCRE2's Unicode
// classes; each piece's UTF-8 bytes mapped to printable characters, merged by
// the ranks of merges.txt, the last symbol of a word marked "</w>", and looked
// up in vocab.json. ftfy's mojibake repair is not applied.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace openplace {

class ClipTokenizer {
 public:
  // vocab.json (token -> id) and merges.txt ("#version" header, then "a b" per
  // line, most frequent first). Throws FileError naming the file.
  ClipTokenizer(const std::filesystem::path& vocab_json, const std::filesystem::path& merges_txt);
  ~ClipTokenizer();
  ClipTokenizer(const ClipTokenizer&) = delete;
  ClipTokenizer& operator=(const ClipTokenizer&) = delete;

  // BPE token ids of the text, without start and end tokens.
  std::vector<int32_t> Encode(const std::string& text) const;
  // [start] + tokens + [end], truncated to `context_length` with the end
  // token kept last, then padded with `pad_id` to `context_length`.
  std::vector<int32_t> EncodeForModel(const std::string& text, int context_length, int32_t pad_id = 0) const;

  int32_t start_id() const { return start_id_; }
  int32_t end_id() const { return end_id_; }
  size_t vocabulary_size() const { return vocab_.size(); }

  // The cleaned, lower-cased text and its pre-tokenised pieces (for tests).
  static std::string Clean(const std::string& text);
  std::vector<std::string> Pieces(const std::string& cleaned) const;

 private:
  std::string Bpe(const std::string& piece) const;  // space-separated symbols
  std::unordered_map<std::string, int32_t> vocab_;
  std::map<std::pair<std::string, std::string>, int> ranks_;
  std::vector<std::string> byte_to_unicode_;  // UTF-8 of the printable character for each byte
  int32_t start_id_ = -1, end_id_ = -1;
  struct Regex;
  std::unique_ptr<Regex> regex_;
};

}  // namespace openplace
