#pragma once
// Private to perception: LCCP's small-segment merge, without PCL (lccp.hpp needs PCL's headers; the tests
// that check this do not).

#include <cstddef>
#include <cstdint>
#include <map>

namespace vhgrasp::perception::detail {

/// LCCP's segments of at most min_size supervoxels merged into a neighbour, independently of memory
/// addresses. segment_of maps supervoxel labels to segments; on return every segment is named after its
/// smallest supervoxel label, and each segment of at most min_size supervoxels has joined its largest
/// adjacent segment (adjacency: pairs of adjacent supervoxels; the neighbour at least as large; ties: the
/// smallest name), small segments visited by name, in passes until none joins (a segment grown in a pass does
/// not join another in it). A small segment with no neighbour stays.
void MergeSmallSegments(std::map<std::uint32_t, std::uint32_t>& segment_of,
                        const std::multimap<std::uint32_t, std::uint32_t>& adjacency, std::size_t min_size);

}  // namespace vhgrasp::perception::detail
