#pragma once
// The XDMF companion of a run file (docs/runs.md, "XDMF"): RUN.xmf lists the snapshots of
// /particles/all as a temporal collection of Polyvertex grids that ParaView opens with any of
// its readers (XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT).
//
// ParaView's Xdmf3 readers cannot read an XDMF hyperslab (ItemType="HyperSlab"): they ask a
// DataItem for its number type before reading it, and a hyperslab has none until read
// ("Skipping unrecognized array type [None]", 0 points). Xdmf3's own hyperslab syntax
// ("file:/path|start:stride:count:dims") is refused by the legacy reader. So each snapshot row
// gets its own dataset, an HDF5 virtual dataset that maps row k of /particles/all/<name>/value
// (no copy of the data), and the XML points at those whole datasets.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace chute::dem::io {

/// Creates /xdmf/snapshot_<k>/{position,velocity,omega,id} for every row k of
/// /particles/all/position/value in `file` (views into the same file: "." as source). Nothing
/// without snapshots; throws RunError when HDF5 refuses.
void write_xdmf_views(hid_t file);

/// Writes <stem>.xmf next to the run file `h5_path` (write to a temporary, then rename), for
/// `snapshots` (step, time; row k of /particles/all is snapshots[k]) of `grains` grains.
void write_xdmf(const std::string& h5_path,
                const std::vector<std::pair<std::uint64_t, double>>& snapshots, std::size_t grains);

} // namespace chute::dem::io
