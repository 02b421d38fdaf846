#pragma once
// Conformal prediction over rooms (the Select stage): Adaptive Conformal
// Prediction (APS-style cumulative scores), its regularised form RAPS, the
// plain CP baseline and top-1. Equation numbers are the paper's;
// docs/SELECTION.md has the derivations. RAPS follows Angelopoulos et al.,
// "Uncertainty Sets for Image Classifiers using Conformal Prediction", ICLR 2021.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace openplace {

enum class ConformalMethod { kAcp, kRaps, kCp, kTop1 };
enum class Coverage {
  kAll,  // the set must hold every true room (default)
  kAny,  // the set must hold at least one true room
};

// The kind of ACP and RAPS set (CP and top-1 are the same in every kind):
// - kConservative: Eq. (12), calibrated with Eq. (6)'s score, the mass up to
//   and including the true room. The set also keeps the room that crosses
//   q_hat, so it holds a right room more often than promised (never empty).
// - kRandomized: randomised APS, u drawn per instruction: coverage exact, the
//   set possibly empty.
// - kTight: the same sets as kConservative (never empty), calibrated with the
//   score those sets test: the mass ranked above the true room (APS's
//   E(x, y, u) at u = 0). Exchangeability gives coverage >= 1 - alpha for
//   this score as for any other, without the conservative slack.
enum class SetKind { kConservative, kRandomized, kTight };

ConformalMethod ParseConformalMethod(const std::string& name);  // "acp" | "raps" | "cp" | "top1"; throws Error
std::string ConformalMethodName(ConformalMethod method);
Coverage ParseCoverage(const std::string& name);  // "all" | "any"; throws Error
std::string CoverageName(Coverage coverage);
SetKind ParseSetKind(const std::string& name);  // "conservative" | "randomized" | "tight"; throws Error
std::string SetKindName(SetKind kind);

inline constexpr double kInfiniteQuantile = std::numeric_limits<double>::infinity();

// pi: room indices from most to least likely; equal scores keep index order,
// so ties are broken the same way every time.
std::vector<int> RankOrder(const std::vector<double>& scores);

// Eq. (5), (7), (10): s(X, Y_pi(k)) = sum_{j<=k} f(X, Y_pi(j)), in rank order.
std::vector<double> CumulativeScores(const std::vector<double>& scores, const std::vector<int>& order);

// Eq. (6): the non-conformity of a calibration sample: the cumulative score
// at the rank of its last (kAll) or first (kAny) true room. Randomised APS
// (`u` in [0, 1]) replaces the cumulative score at that rank k by
// s_{k-1} + u * f_pi(k). Throws Error when `truth` is empty or out of range.
double AcpNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage,
                        bool randomized = false, double u = 1.0);

// RAPS regulariser: lambda * (o(y) - k_reg)^+, o(y) the rank of y counted
// from 1. Penalising deep ranks keeps the noisy tail of small scores out of
// the sets; the first k_reg ranks are free.
struct RapsParams {
  double lambda = 0;  // >= 0; 0 gives ACP exactly
  int k_reg = 0;      // >= 0
};

// RAPS non-conformity: the cumulative score at the rank k (0-based) of the
// last (kAll) or first (kAny) true room plus lambda * (k + 1 - k_reg)^+.
// Randomised (the paper's E(x, y, u)): s_{k-1} + u * f_pi(k) + the same
// penalty. Throws Error for a bad truth (as ACP) or bad params.
double RapsNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage,
                         const RapsParams& params, bool randomized = false, double u = 1.0);

// CP baseline: 1 - f(X, y) of the true room, the largest over the true rooms
// for kAll and the smallest for kAny.
double CpNonconformity(const std::vector<double>& scores, const std::vector<int>& truth, Coverage coverage);

// Eq. (8), (11): the ceil((n + 1)(1 - alpha))-th smallest calibration score;
// +infinity (the full set) when that rank exceeds n (including n = 0).
double ConformalQuantile(std::vector<double> calibration_scores, double alpha);
// Smallest calibration set for which the quantile is finite at alpha.
int MinimumCalibrationSize(double alpha);

// Eq. (8) with a confidence margin for dependent calibration samples. The
// pairs of a calibration are not independent: each instruction is asked in
// many buildings and each building answers many instructions, so a phrasing
// the typing misreads fails in every building at once, and the coverage of
// a threshold on new instructions varies far more than the pair count says.
// For the threshold at sorted position k (1-based), the lower bound is
//   L_k = k / (n + 1) - z * SE_k,
// SE_k the two-way cluster-robust standard error (Cameron, Gelbach and
// Miller, 2011) of the share of samples at or below it, clustered by
// instruction and by building: V = V_instruction + V_building - V_pair,
// V_G = sum_g (c_g - m_g p)^2 / n^2 over the groups g of G (m_g samples,
// c_g of them at or below the threshold, p = k / n), each term times the
// small-sample factor G / (G - 1) of its G groups (infinite for a single
// group: one instruction says nothing about new ones), and never below the
// independent pairs' p (1 - p) / (n - 1). With z = 0, L_k >= 1 - alpha is
// Eq. (8)'s rank exactly. Ties are counted in sorted order. The result is the
// running maximum of L_k (non-decreasing: the first k to reach a level is the
// same). Throws Error when the groups do not match the scores, the scores are
// not sorted or z < 0.
std::vector<double> CoverageLowerBounds(const std::vector<double>& sorted_scores, const std::vector<int>& instruction,
                                        const std::vector<int>& building, double z);
// The smallest sorted score whose lower bound reaches 1 - alpha; +infinity
// (the full set) when none does. `lower_bounds` from CoverageLowerBounds.
double ConfidentQuantile(const std::vector<double>& sorted_scores, const std::vector<double>& lower_bounds,
                         double alpha);
// Whether `confidence` is one a threshold can be chosen at: 0 (the plain
// quantile) or in [0.5, 1).
inline bool IsConfidence(double confidence) { return confidence == 0 || (confidence >= 0.5 && confidence < 1); }
// The standard normal quantile: z with P(Z <= z) = confidence, confidence in
// [0.5, 1) (0.9 -> 1.2816). Throws Error outside that range.
double NormalQuantile(double confidence);

// Eq. (12): the rooms in order pi up to and including the first one whose
// cumulative score exceeds q_hat (k = sup{k' : s_k' <= q_hat} + 1, capped at
// n). Randomised: the rooms y with s_{k(y)-1} + u * f_y <= q_hat (a prefix of
// pi, possibly empty), which makes the coverage exact rather than
// conservative. Returned in rank order.
std::vector<int> AcpSet(const std::vector<double>& scores, double q_hat, bool randomized = false, double u = 1.0);
// RAPS (the paper's Algorithm 2 and C*(x, u, tau)): Eq. (12) with the
// penalised cumulative score s_k + lambda * (k + 1 - k_reg)^+, which is
// non-decreasing in k, so the set is again a prefix of pi. Randomised: the
// rooms whose randomised penalised score is <= q_hat (possibly empty).
std::vector<int> RapsSet(const std::vector<double>& scores, double q_hat, const RapsParams& params,
                         bool randomized = false, double u = 1.0);
// CP: {y : 1 - f(X, y) <= q_hat}, in rank order (may be empty).
std::vector<int> CpSet(const std::vector<double>& scores, double q_hat);
// Top-1: the highest-scored room.
std::vector<int> Top1Set(const std::vector<double>& scores);

// The set of `method` (q_hat ignored for top-1, `raps` used only by kRaps).
std::vector<int> PredictionSet(ConformalMethod method, const std::vector<double>& scores, double q_hat,
                               bool randomized = false, double u = 1.0, const RapsParams& raps = {});
// Non-conformity of `method` (kAcp, kRaps or kCp).
double Nonconformity(ConformalMethod method, const std::vector<double>& scores, const std::vector<int>& truth,
                     Coverage coverage, bool randomized = false, double u = 1.0, const RapsParams& raps = {});
// The same for a kind of set: `u` is used by kRandomized only (kTight is the
// randomised rule at u = 0, kConservative the non-randomised one).
std::vector<int> PredictionSet(ConformalMethod method, const std::vector<double>& scores, double q_hat, SetKind kind,
                               double u, const RapsParams& raps = {});
double Nonconformity(ConformalMethod method, const std::vector<double>& scores, const std::vector<int>& truth,
                     Coverage coverage, SetKind kind, double u, const RapsParams& raps = {});

// Whether `set` covers `truth` in the sense of `coverage`.
bool Covers(const std::vector<int>& set, const std::vector<int>& truth, Coverage coverage);
// |A n B| / |A u B| (1 when both are empty).
double SetIoU(const std::vector<int>& a, const std::vector<int>& b);

}  // namespace openplace
