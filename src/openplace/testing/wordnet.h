#pragma once
// Test-only: whether the WordNet database the lexical encoder reads by default
// is installed (Debian's wordnet-base, or $OPENPLACE_WORDNET_DIR); tests that
// need it skip without it.
#include <filesystem>

#include "openplace/encode/wordnet.h"

namespace openplace::testing_util {

inline bool HaveWordNet() { return std::filesystem::exists(WordNet::DefaultDirectory() / "data.noun"); }

}  // namespace openplace::testing_util
