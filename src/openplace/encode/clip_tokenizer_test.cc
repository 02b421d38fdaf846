#include "openplace/encode/clip_tokenizer.h"

#include <gtest/gtest.h>

#include "openplace/testing/test_util.h"
#include "openplace/util/error.h"

namespace openplace {
namespace {

// A tiny vocabulary in CLIP's format; the expected ids follow from the merge
// ranks by hand (see each case).
std::unique_ptr<ClipTokenizer> Tiny(const std::filesystem::path& dir) {
  testing_util::WriteBytes(dir / "vocab.json",
                           R"({"h": 1, "e": 2, "l": 3, "o</w>": 4, "he": 5, "ll": 6, "hell": 7, "hello</w>": 8,
                               "i</w>": 9, "!</w>": 10, "<|startoftext|>": 11, "<|endoftext|>": 12,
                               "'s</w>": 13, "2</w>": 14, "3</w>": 15, "\u00c3": 16, "\u00a9</w>": 17,
                               "\u00c3\u00a9</w>": 18, "t</w>": 19, "i": 20})");
  testing_util::WriteBytes(dir / "merges.txt",
                           "#version: 0.2\nh e\nl l\nl o</w>\nhe ll\nhell o</w>\n\u00c3 \u00a9</w>\n' s</w>\n");
  return std::make_unique<ClipTokenizer>(dir / "vocab.json", dir / "merges.txt");
}

TEST(ClipTokenizer, CleansAndSplitsLikeClip) {
  EXPECT_EQ(ClipTokenizer::Clean("  Tom &amp;   Jerry\n\tÉTÉ  "), "tom & jerry été");
  const auto tok = Tiny(testing_util::ScratchDir());
  EXPECT_EQ(tok->Pieces("hello, it's 23!!"), (std::vector<std::string>{"hello", ",", "it", "'s", "2", "3", "!!"}));
  EXPECT_EQ(tok->Pieces("<|startoftext|>a"), (std::vector<std::string>{"<|startoftext|>", "a"}));
}

TEST(ClipTokenizer, MergesByRankAndMarksWordEnds) {
  const auto tok = Tiny(testing_util::ScratchDir());
  // hello: (h e) -> he, (l l) -> ll, (he ll) -> hell, (hell o</w>) -> hello</w>.
  EXPECT_EQ(tok->Encode("Hello"), std::vector<int32_t>{8});
  // hi: no merge of h and i</w>; "!" is its own piece.
  EXPECT_EQ(tok->Encode("hello hi!"), (std::vector<int32_t>{8, 1, 9, 10}));
  // é is two UTF-8 bytes, mapped to Ã and ©, then merged.
  EXPECT_EQ(tok->Encode("É"), std::vector<int32_t>{18});
  // A contraction is its own piece: "it" (i, t</w>: no merge) then "'s" (one symbol '+s</w>).
  EXPECT_EQ(tok->Encode("it's"), (std::vector<int32_t>{20, 19, 13}));
}

TEST(ClipTokenizer, ModelInputsKeepTheEndTokenAndPad) {
  const auto tok = Tiny(testing_util::ScratchDir());
  EXPECT_EQ(tok->EncodeForModel("hello", 5), (std::vector<int32_t>{11, 8, 12, 0, 0}));
  EXPECT_EQ(tok->EncodeForModel("hello", 5, 12), (std::vector<int32_t>{11, 8, 12, 12, 12}));
  EXPECT_EQ(tok->EncodeForModel("hello hi! hi!", 4), (std::vector<int32_t>{11, 8, 1, 12}));
  EXPECT_THROW(tok->Encode("x"), Error);  // not in this tiny vocabulary
}

TEST(ClipTokenizer, BadFilesNameTheFile) {
  const auto dir = testing_util::ScratchDir();
  testing_util::WriteBytes(dir / "vocab.json", R"({"a": 1})");
  testing_util::WriteBytes(dir / "merges.txt", "#version: 0.2\n");
  testing_util::ExpectFileError([&] { ClipTokenizer(dir / "vocab.json", dir / "merges.txt"); },
                                "no <|startoftext|> token");
  testing_util::WriteBytes(dir / "vocab.json", R"({"<|startoftext|>": 1, "<|endoftext|>": 2})");
  testing_util::WriteBytes(dir / "merges.txt", "#version: 0.2\nab\n");
  testing_util::ExpectFileError([&] { ClipTokenizer(dir / "vocab.json", dir / "merges.txt"); }, "merges.txt:2");
  testing_util::WriteBytes(dir / "vocab.json", "[1, 2]");
  testing_util::ExpectFileError([&] { ClipTokenizer(dir / "vocab.json", dir / "merges.txt"); }, "vocab.json");
}

}  // namespace
}  // namespace openplace
