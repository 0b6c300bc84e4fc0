#pragma once
// A read-only snapshot of a small fully connected network (the PPO actor or critic), evaluated
// in C++ for collecting rollouts: the trainer in PyTorch owns the weights and their gradients;
// this copy only runs them forward between two updates.
#include <cstddef>
#include <vector>

namespace rfppo {

/// Dense layers y = x W + b, ReLU between them, none after the last (paper II.A.2). W is
/// row-major [inputs, outputs] (x is a row vector), float32 like the trainer's weights.
class DenseNetwork {
 public:
  /// Appends a layer; throws std::invalid_argument when the sizes do not chain or a value is
  /// not finite.
  void addLayer(std::vector<float> weight, std::vector<float> bias, std::size_t inputs, std::size_t outputs);
  std::size_t inputSize() const;
  std::size_t outputSize() const;
  std::size_t layerCount() const { return layers_.size(); }
  /// A bound on |every output| (and on every hidden value) over all inputs with |x_i| <= input_bound,
  /// by interval propagation in double: |y_j| <= sum_i |W_ij| |x_i| + |b_j|, ReLU keeping the bound.
  double outputBound(double input_bound) const;
  /// out[batch, outputSize()] for x[batch, inputSize()], both row-major. `scratch` is resized
  /// as needed (kept by the caller so repeated calls do not allocate).
  void forward(const float* x, std::size_t batch, float* out, std::vector<float>& scratch) const;

 private:
  struct Layer {
    std::size_t inputs, outputs;
    std::vector<float> weight, bias;
  };
  std::vector<Layer> layers_;
};

}  // namespace rfppo
