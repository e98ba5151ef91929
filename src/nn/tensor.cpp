#include "vhgrasp/nn/tensor.hpp"

#include <algorithm>
#include <cstdlib>
#include <new>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::nn {
namespace {

template <class Shape>
std::size_t Count(const Shape& shape) {
  if (shape.size() == 0) return 0;  // an empty shape is an empty tensor (there are no scalars)
  std::size_t n = 1;
  for (int d : shape) {
    if (d < 0) {
      throw InvalidArgument("Tensor: negative dimension in shape " +
                            Tensor::ShapeString(std::vector<int>(shape.begin(), shape.end())));
    }
    n *= static_cast<std::size_t>(d);
  }
  return n;
}

}  // namespace

void Tensor::Free::operator()(float* p) const { std::free(p); }

Tensor::Tensor(std::vector<int> shape) {
  Resize(shape);
  if (size_ > 0) std::fill(data_.get(), data_.get() + size_, 0.0F);
}

Tensor::Tensor(const Tensor& other) : Tensor() { *this = other; }

Tensor& Tensor::operator=(const Tensor& other) {
  if (this == &other) return *this;
  Resize(other.shape_);
  if (size_ > 0) std::copy(other.data(), other.data() + size_, data_.get());
  return *this;
}

void Tensor::Resize(std::initializer_list<int> shape) {
  SetSize(Count(shape));
  shape_.assign(shape.begin(), shape.end());
}

void Tensor::Resize(const std::vector<int>& shape) {
  SetSize(Count(shape));
  shape_ = shape;
}

void Tensor::SetSize(std::size_t n) {
  if (n > capacity_) {
    // 64-byte alignment (a cache line, one AVX-512 vector), padded to a whole number of lines, plus one line
    // of slack: vector kernels may read or write up to 15 floats past the end.
    const std::size_t bytes = ((n * sizeof(float) + 63) / 64) * 64 + 64;
    auto* p = static_cast<float*>(std::aligned_alloc(64, bytes));
    if (p == nullptr) throw std::bad_alloc();
    data_.reset(p);
    capacity_ = bytes / sizeof(float) - 16;
  }
  size_ = n;
}

std::string Tensor::ShapeString() const { return ShapeString(shape_); }

std::string Tensor::ShapeString(const std::vector<int>& shape) {
  std::string s;
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "×" : "") + std::to_string(shape[i]);
  return s.empty() ? "empty" : s;
}

}  // namespace vhgrasp::nn
