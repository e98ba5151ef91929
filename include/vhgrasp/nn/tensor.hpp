#pragma once
/// \file
/// A dense float32 tensor, row-major, 64-byte aligned: (N, C, D, H, W) for volumes, (N, F) for features.

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

namespace vhgrasp::nn {

/// Row-major float32 storage with a shape; the last dimension is contiguous. Resize keeps the allocation when
/// the new size fits, so buffers reused across calls stop allocating after the first. Every allocation has 16
/// floats of slack after its capacity, which vector kernels may touch.
class Tensor {
 public:
  Tensor() = default;
  /// A zero-filled tensor; an empty shape gives an empty tensor. Throws InvalidArgument for a negative
  /// dimension.
  explicit Tensor(std::vector<int> shape);
  Tensor(const Tensor& other);
  Tensor& operator=(const Tensor& other);
  Tensor(Tensor&&) noexcept = default;
  Tensor& operator=(Tensor&&) noexcept = default;

  const std::vector<int>& shape() const { return shape_; }
  int rank() const { return static_cast<int>(shape_.size()); }
  int dim(int i) const { return shape_[static_cast<std::size_t>(i)]; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  float* data() { return data_.get(); }
  const float* data() const { return data_.get(); }
  float& operator[](std::size_t i) { return data_[i]; }
  float operator[](std::size_t i) const { return data_[i]; }

  /// Changes the shape; the contents are unspecified afterwards. Allocates only when the size grows past the
  /// capacity.
  void Resize(const std::vector<int>& shape);
  /// The same for a braced list (Resize({n, c})) without building a vector: allocation-free on reuse.
  void Resize(std::initializer_list<int> shape);
  /// "2×32×32×32".
  std::string ShapeString() const;
  static std::string ShapeString(const std::vector<int>& shape);

 private:
  /// Sets the size to n elements, growing the allocation when it does not fit.
  void SetSize(std::size_t n);
  struct Free {
    void operator()(float* p) const;
  };
  std::vector<int> shape_;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
  std::unique_ptr<float[], Free> data_;
};

}  // namespace vhgrasp::nn
