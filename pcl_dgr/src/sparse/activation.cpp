#include <pcl_dgr/sparse/activation.h>

#include <cmath>

namespace pcl_dgr {
namespace sparse {

SparseTensor relu(const SparseTensor& x) { return x.withFeatures(x.features().cwiseMax(0.0f)); }

FeatureMatrix reluBackward(const FeatureMatrix& grad_output, const FeatureMatrix& output)
{
  if (grad_output.rows() != output.rows() || grad_output.cols() != output.cols())
    throw std::invalid_argument("reluBackward: shape mismatch");
  return (output.array() > 0.0f).select(grad_output, 0.0f);
}

FeatureMatrix sigmoid(const FeatureMatrix& x)
{
  FeatureMatrix y(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const float v = x.data()[i];
    // Split by sign so that exp never overflows.
    if (v >= 0.0f) {
      y.data()[i] = 1.0f / (1.0f + std::exp(-v));
    } else {
      const float e = std::exp(v);
      y.data()[i] = e / (1.0f + e);
    }
  }
  return y;
}

FeatureMatrix sigmoidBackward(const FeatureMatrix& grad_output, const FeatureMatrix& output)
{
  if (grad_output.rows() != output.rows() || grad_output.cols() != output.cols())
    throw std::invalid_argument("sigmoidBackward: shape mismatch");
  return grad_output.array() * output.array() * (1.0f - output.array());
}

SparseTensor concatenate(const SparseTensor& a, const SparseTensor& b)
{
  if (a.isNull() || b.isNull() || a.manager() != b.manager() || a.tensorStride() != b.tensorStride())
    throw std::invalid_argument("concatenate: tensors must share coordinate manager and tensor stride");
  const FeatureMatrix& A = a.features();
  const FeatureMatrix& B = b.features();
  FeatureMatrix C(A.rows(), A.cols() + B.cols());
  C.leftCols(A.cols()) = A;
  C.rightCols(B.cols()) = B;
  return a.withFeatures(std::move(C));
}

FeatureMatrix normalizeRows(const FeatureMatrix& x, float eps)
{
  FeatureMatrix y(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    y.row(i) = x.row(i) / (x.row(i).norm() + eps);
  return y;
}

FeatureMatrix normalizeRowsBackward(const FeatureMatrix& grad_output, const FeatureMatrix& input, float eps)
{
  if (grad_output.rows() != input.rows() || grad_output.cols() != input.cols())
    throw std::invalid_argument("normalizeRowsBackward: shape mismatch");
  FeatureMatrix dx(input.rows(), input.cols());
  for (Eigen::Index i = 0; i < input.rows(); ++i) {
    const float nrm = input.row(i).norm();
    const float den = nrm + eps;
    // y = x / (|x| + eps): dy/dx = I / den - x x^T / (|x| den^2)
    const float dot = grad_output.row(i).dot(input.row(i));
    if (nrm > 0.0f)
      dx.row(i) = grad_output.row(i) / den - input.row(i) * (dot / (nrm * den * den));
    else
      dx.row(i) = grad_output.row(i) / den;
  }
  return dx;
}

} // namespace sparse
} // namespace pcl_dgr
