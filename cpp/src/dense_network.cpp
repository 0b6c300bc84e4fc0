#include "rfppo/dense_network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rfppo {

namespace {

// One dense layer for a batch, y = x W + b (optionally ReLU). Blocks of 4 rows x 32 outputs
// keep their sums in registers across the input loop (each loaded weight serves 4 rows); the
// rest (narrow outputs, the last rows) takes the plain loop. On x86-64 with GCC or Clang the
// function is compiled for AVX-512, AVX2+FMA and baseline SSE2, chosen at load time (no
// -march flag needed). Results do not depend on the blocking: each output sums its inputs in
// order k = 0, 1, ... either way.
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void denseLayer(const float* __restrict x, std::size_t batch, std::size_t inputs, const float* __restrict w,
                const float* __restrict b, std::size_t outputs, bool relu, float* __restrict y) {
  constexpr std::size_t kRows = 4, kCols = 32;
  const std::size_t block_rows = batch - batch % kRows, block_cols = outputs - outputs % kCols;
  for (std::size_t n = 0; n < block_rows; n += kRows)
    for (std::size_t j0 = 0; j0 < block_cols; j0 += kCols) {
      float acc[kRows][kCols];
      for (std::size_t r = 0; r < kRows; ++r)
        for (std::size_t j = 0; j < kCols; ++j) acc[r][j] = b[j0 + j];
      for (std::size_t k = 0; k < inputs; ++k) {
        const float* wk = w + k * outputs + j0;
        for (std::size_t r = 0; r < kRows; ++r) {
          const float xk = x[(n + r) * inputs + k];
          for (std::size_t j = 0; j < kCols; ++j) acc[r][j] += xk * wk[j];
        }
      }
      for (std::size_t r = 0; r < kRows; ++r)
        for (std::size_t j = 0; j < kCols; ++j) y[(n + r) * outputs + j0 + j] = relu ? std::max(acc[r][j], 0.0f) : acc[r][j];
    }
  // the rest: all rows for the columns past the blocks, the last rows for the blocked columns
  for (std::size_t n = 0; n < batch; ++n) {
    const std::size_t j_begin = n < block_rows ? block_cols : 0;
    if (j_begin == outputs) continue;
    const float* xn = x + n * inputs;
    float* yn = y + n * outputs;
    for (std::size_t j = j_begin; j < outputs; ++j) yn[j] = b[j];
    for (std::size_t k = 0; k < inputs; ++k) {
      const float xk = xn[k];
      const float* wk = w + k * outputs;
      for (std::size_t j = j_begin; j < outputs; ++j) yn[j] += xk * wk[j];
    }
    if (relu)
      for (std::size_t j = j_begin; j < outputs; ++j) yn[j] = std::max(yn[j], 0.0f);
  }
}

}  // namespace

void DenseNetwork::addLayer(std::vector<float> weight, std::vector<float> bias, std::size_t inputs,
                            std::size_t outputs) {
  constexpr std::size_t kMaxWidth = std::size_t{1} << 20;  // so that inputs x outputs cannot overflow
  if (inputs == 0 || outputs == 0 || inputs > kMaxWidth || outputs > kMaxWidth)
    throw std::invalid_argument("a dense layer needs 1 to 1048576 inputs and outputs (got " + std::to_string(inputs) +
                                " x " + std::to_string(outputs) + ")");
  if (weight.size() != inputs * outputs)
    throw std::invalid_argument("dense layer weight has " + std::to_string(weight.size()) + " values, expected " +
                                std::to_string(inputs) + " x " + std::to_string(outputs));
  if (bias.size() != outputs)
    throw std::invalid_argument("dense layer bias has " + std::to_string(bias.size()) + " values, expected " +
                                std::to_string(outputs));
  if (!layers_.empty() && layers_.back().outputs != inputs)
    throw std::invalid_argument("dense layer " + std::to_string(layers_.size()) + " takes " + std::to_string(inputs) +
                                " inputs but the previous layer gives " + std::to_string(layers_.back().outputs));
  for (const std::vector<float>* v : {&weight, &bias})
    for (float value : *v)
      if (!std::isfinite(value))
        throw std::invalid_argument("dense layer " + std::to_string(layers_.size()) + " holds a non-finite value (" +
                                    std::to_string(value) + ")");
  layers_.push_back(Layer{inputs, outputs, std::move(weight), std::move(bias)});
}

std::size_t DenseNetwork::inputSize() const {
  if (layers_.empty()) throw std::logic_error("the dense network has no layers");
  return layers_.front().inputs;
}

std::size_t DenseNetwork::outputSize() const {
  if (layers_.empty()) throw std::logic_error("the dense network has no layers");
  return layers_.back().outputs;
}

double DenseNetwork::outputBound(double input_bound) const {
  if (layers_.empty()) throw std::logic_error("the dense network has no layers");
  std::vector<double> bound(layers_.front().inputs, input_bound), next;
  double widest = input_bound;
  for (const Layer& l : layers_) {
    next.assign(l.outputs, 0.0);
    for (std::size_t j = 0; j < l.outputs; ++j) next[j] = std::abs(static_cast<double>(l.bias[j]));
    for (std::size_t i = 0; i < l.inputs; ++i)
      for (std::size_t j = 0; j < l.outputs; ++j)
        next[j] += std::abs(static_cast<double>(l.weight[i * l.outputs + j])) * bound[i];
    bound.swap(next);
    for (double b : bound) widest = std::max(widest, b);
  }
  return widest;
}

void DenseNetwork::forward(const float* x, std::size_t batch, float* out, std::vector<float>& scratch) const {
  if (layers_.empty()) throw std::logic_error("the dense network has no layers");
  std::size_t widest = 0;
  for (const Layer& l : layers_) widest = std::max(widest, l.outputs);
  scratch.resize(2 * batch * widest);
  float* buffers[2] = {scratch.data(), scratch.data() + batch * widest};
  const float* in = x;
  for (std::size_t k = 0; k < layers_.size(); ++k) {
    const Layer& l = layers_[k];
    const bool last = k + 1 == layers_.size();
    float* y = last ? out : buffers[k % 2];
    denseLayer(in, batch, l.inputs, l.weight.data(), l.bias.data(), l.outputs, !last, y);
    in = y;
  }
}

}  // namespace rfppo
