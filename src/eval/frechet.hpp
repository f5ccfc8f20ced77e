// Fréchet distance between two Gaussians fitted to sample sets (rows are samples): the FGD of
// the GENEA numerical evaluations, ||mu1 - mu2||² + tr(S1) + tr(S2) - 2 tr((S1 S2)^½), with the
// covariances as np.cov computes them (divided by N - 1). A result that rounding makes
// slightly negative (identical sets) is returned as 0.
#pragma once
#include <Eigen/Core>

#include "motion/skeleton.hpp"  // FrameMatrix

namespace transgesture {

struct Gaussian {
  Eigen::VectorXd mean;  // [dims]
  Eigen::MatrixXd cov;   // [dims, dims], unbiased (N - 1)
};

// Needs at least 2 finite rows; throws Error naming `where` otherwise.
Gaussian fit_gaussian(const FrameMatrix& samples, const char* where = "frechet");

// tr((A B)^½) for symmetric positive semi-definite A and B, computed stably as
// tr((A^½ B A^½)^½): both square roots are of symmetric matrices (self-adjoint
// eigendecompositions), and eigenvalues that rounding makes slightly negative count as 0.
double trace_sqrt_product(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

double frechet_distance(const Gaussian& a, const Gaussian& b);

// From the samples themselves. With fewer samples than dimensions (raw-space FGD: thousands
// of dimensions, hundreds of windows) the covariance route costs O(dims³); the sample route
// uses tr((S1 S2)^½) = Σ singular values of Xa Xbᵀ / sqrt((na − 1)(nb − 1)) for centred Xa,
// Xb (the nonzero eigenvalues of S1 S2 are those of (Xa Xbᵀ)(Xa Xbᵀ)ᵀ), exact in theory and
// O(na·nb·dims). kAuto picks the cheaper.
enum class FrechetRoute { kAuto, kCovariance, kSamples };
double frechet_distance(const FrameMatrix& a, const FrameMatrix& b, FrechetRoute route = FrechetRoute::kAuto);

}  // namespace transgesture
