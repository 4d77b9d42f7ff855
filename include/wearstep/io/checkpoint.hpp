#pragma once
// HDF5 checkpoints: the versioned, documented schema of docs/checkpoint.md.
#include <string>

#include "wearstep/state/state.hpp"

namespace wearstep {

inline constexpr const char* checkpoint_format_name = "wearstep-checkpoint";
inline constexpr int checkpoint_format_version = 7;  // 2: shapes, orientations, principal inertia, warm starts, contact stats; 3: pair gaps; 4: image pairs (half bowl); 5: warm-start steps; 6: warm-start frames, pooled ensemble tallies, window-start key and members in the provenance; 7: per-area wear coefficient, calibration point, node motion per erosion
inline constexpr int checkpoint_format_oldest_readable = 2;  // version 2 files read with zero pair gaps

// Writes `state` to `path` atomically: the data go to a temporary file beside `path`, which is
// flushed, closed and renamed into place. Throws Error if `path` exists and !overwrite.
void write_checkpoint(const std::string& path, const State& state, bool overwrite);

// Reads a checkpoint. Checks format name and version before anything else; a truncated,
// corrupted, foreign or newer file throws CheckpointError with a one-line message naming the
// file and what is wrong. Never returns a half-read state.
State read_checkpoint(const std::string& path);

// Hex digest of everything that decides the future trajectory (all groups but /provenance),
// independent of HDF5 layout details. Equal states give equal hashes.
std::string state_content_hash(const State& state);

// Fingerprint of a state at the start of a window, blind to what makes an ensemble's members
// differ: the particle velocities (fork --seed) and time.window_revolutions (a shorter member
// window). Members forked from one checkpoint share it; anything else that differs (another
// checkpoint, another window, another case key) gives another key. The same 32 hex digits as
// the content hash, from a stream that starts with another tag.
std::string window_start_key(const State& state);

}  // namespace wearstep
