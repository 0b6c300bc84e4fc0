#include "rfppo/dense_network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace rfppo {

namespace {

// One dense layer for a batch, y = x W + b (optionally ReLU). The inner loop runs over the
// outputs of one input row, so it vectorises; on x86-64 with GCC or Clang it is compiled for
// AVX-512, AVX2+FMA and baseline SSE2, chosen at load time (no -march flag needed).
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void denseLayer(const float* __restrict x, std::size_t batch, std::size_t inputs, const float* __restrict w,
                const float* __restrict b, std::size_t outputs, bool relu, float* __restrict y) {
  for (std::size_t n = 0; n < batch; ++n) {
    const float* xn = x + n * inputs;
    float* yn = y + n * outputs;
    for (std::size_t j = 0; j < outputs; ++j) yn[j] = b[j];
    for (std::size_t k = 0; k < inputs; ++k) {
      const float xk = xn[k];
      const float* wk = w + k * outputs;
      for (std::size_t j = 0; j < outputs; ++j) yn[j] += xk * wk[j];
    }
    if (relu)
      for (std::size_t j = 0; j < outputs; ++j) yn[j] = std::max(yn[j], 0.0f);
  }
}

}  // namespace

void DenseNetwork::addLayer(std::vector<float> weight, std::vector<float> bias, std::size_t inputs,
                            std::size_t outputs) {
  if (inputs == 0 || outputs == 0)
    throw std::invalid_argument("a dense layer needs inputs and outputs > 0 (got " + std::to_string(inputs) + " x " +
                                std::to_string(outputs) + ")");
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
