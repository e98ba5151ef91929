// CGAL's skeletonization headers take ~40 s to compile: they are included here only.
//
// Determinism: CGAL's curvature flow runs on a Polyhedron_3, whose handles are pointers, and it keeps
// std::set<edge/vertex handle> work queues, so the order it collapses edges in — and the skeleton — follows
// the heap addresses malloc happens to hand out (the same mesh gave 81 to 91 skeleton vertices in one
// process). Here every CGAL allocation of this translation unit comes from a monotonic arena: a reserved
// address range handed out in increasing order, so pointer order is allocation order, which is
// deterministic. CGAL_ALLOCATOR must be defined before any CGAL header.
#include "vhgrasp/meshing/skeleton.hpp"

#include <sys/mman.h>

#include <cstddef>
#include <new>

namespace vhgrasp::meshing::detail {

/// A reserved range of virtual memory, handed out by bumping a pointer; freed as a whole.
class MonotonicArena {
 public:
  explicit MonotonicArena(std::size_t reserve) : size_(reserve) {
    void* p =
        mmap(nullptr, reserve, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    base_ = static_cast<std::byte*>(p);
    previous_ = current_;
    current_ = this;
  }
  ~MonotonicArena() {
    current_ = previous_;
    munmap(base_, size_);
  }
  MonotonicArena(const MonotonicArena&) = delete;
  MonotonicArena& operator=(const MonotonicArena&) = delete;

  void* Allocate(std::size_t bytes) {
    const std::size_t start = (used_ + alignof(std::max_align_t) - 1) & ~(alignof(std::max_align_t) - 1);
    if (start + bytes > size_) throw std::bad_alloc();
    used_ = start + bytes;
    return base_ + start;
  }
  bool Owns(const void* p) const {
    const auto* b = static_cast<const std::byte*>(p);
    return b >= base_ && b < base_ + size_;
  }
  std::size_t used() const { return used_; }
  static MonotonicArena* current() { return current_; }

 private:
  std::byte* base_ = nullptr;
  std::size_t size_ = 0;
  std::size_t used_ = 0;
  MonotonicArena* previous_ = nullptr;
  static thread_local MonotonicArena* current_;
};

thread_local MonotonicArena* MonotonicArena::current_ = nullptr;

/// Allocates from the thread's current arena (the heap when there is none); frees only heap memory.
template <class T>
struct ArenaAllocator {
  using value_type = T;
  ArenaAllocator() noexcept = default;
  template <class U>
  ArenaAllocator(const ArenaAllocator<U>&) noexcept {}  // NOLINT: allocators convert implicitly
  template <class U>
  struct rebind {
    using other = ArenaAllocator<U>;
  };
  T* allocate(std::size_t n) {
    MonotonicArena* arena = MonotonicArena::current();
    return static_cast<T*>(arena ? arena->Allocate(n * sizeof(T)) : ::operator new(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t) noexcept {
    MonotonicArena* arena = MonotonicArena::current();
    if (arena == nullptr || !arena->Owns(p)) ::operator delete(p);
  }
  template <class U>
  bool operator==(const ArenaAllocator<U>&) const noexcept {
    return true;
  }
  template <class U>
  bool operator!=(const ArenaAllocator<U>&) const noexcept {
    return false;
  }
};

}  // namespace vhgrasp::meshing::detail

#define CGAL_ALLOCATOR(T) vhgrasp::meshing::detail::ArenaAllocator<T>

#include <CGAL/extract_mean_curvature_flow_skeleton.h>

#include "meshing/cgal_mesh.hpp"
#include "vhgrasp/meshing/decimate.hpp"

namespace vhgrasp::meshing {

std::vector<int> Skeleton::Degrees() const {
  std::vector<int> degree(static_cast<std::size_t>(vertices.cols()), 0);
  for (const auto& [a, b] : edges) {
    ++degree[static_cast<std::size_t>(a)];
    ++degree[static_cast<std::size_t>(b)];
  }
  return degree;
}

void Skeletonizer::Options::Validate() const {
  if (max_faces != 0 && max_faces < 100) {
    throw InvalidArgument("Skeletonizer::Options::max_faces = " + std::to_string(max_faces) +
                          "; must be 0 (no decimation) or >= 100");
  }
}

Skeletonizer::Skeletonizer() : Skeletonizer(Options{}) {}

Skeletonizer::Skeletonizer(Options options) : options_(options) { options_.Validate(); }

Skeleton Skeletonizer::Run(const TriangleMesh& mesh) const {
  detail::RequireClosedSingleComponent(mesh, "Skeletonizer");
  const TriangleMesh coarse = options_.max_faces > 0 && mesh.num_faces() > options_.max_faces
                                  ? Decimate(mesh, options_.max_faces)
                                  : mesh;
  const detail::SurfaceMesh m = detail::ToSurfaceMesh(coarse, "Skeletonizer");
  Skeleton result;
  result.skeletonized_faces = static_cast<int>(m.number_of_faces());
  using Graph = CGAL::Mean_curvature_flow_skeletonization<detail::SurfaceMesh>::Skeleton;
  Graph graph;
  try {
    // 1 GiB of address space, of which a 2000-face mesh touches a few MB.
    const detail::MonotonicArena arena(std::size_t{1} << 30);
    CGAL::extract_mean_curvature_flow_skeleton(m, graph);
  } catch (const CGAL::Failure_exception& e) {
    throw Error(std::string("Skeletonizer: CGAL failed on a mesh of ") + std::to_string(m.number_of_faces()) +
                " faces: " + e.what());
  }
  result.surface_points.resize(3, static_cast<Eigen::Index>(m.number_of_vertices()));
  for (const auto v : m.vertices()) {
    const detail::Point& p = m.point(v);
    result.surface_points.col(static_cast<Eigen::Index>(static_cast<std::size_t>(v))) << p.x(), p.y(), p.z();
  }
  const auto n = boost::num_vertices(graph);
  result.vertices.resize(3, static_cast<Eigen::Index>(n));
  result.mapped.resize(n);
  for (const auto vd : CGAL::make_range(boost::vertices(graph))) {
    const detail::Point& p = graph[vd].point;
    result.vertices.col(static_cast<Eigen::Index>(vd)) << p.x(), p.y(), p.z();
    for (const auto mv : graph[vd].vertices) {
      result.mapped[vd].push_back(static_cast<int>(static_cast<std::size_t>(mv)));
    }
  }
  for (const auto e : CGAL::make_range(boost::edges(graph))) {
    result.edges.emplace_back(static_cast<int>(boost::source(e, graph)),
                              static_cast<int>(boost::target(e, graph)));
  }
  return result;
}

}  // namespace vhgrasp::meshing
