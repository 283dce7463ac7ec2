// io: read a TOML case file into a validated CaseConfig; write the resolved case back.
#pragma once

#include "isph/io/case_config.hpp"

#include <string>
#include <vector>

namespace isph::io
{

/// Read and validate a case file. `overrides` are "dotted.key=value" strings from --set (value
/// in TOML syntax, e.g. boundary.slip_ratio=0.8, case.name="x", particles.kernel=cubic_spline
/// where a bare word is taken as a string); they are applied before validation.
/// Throws isph::InputError naming file, line, key, the value read and the valid range.
CaseConfig read_case_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// The same from a string; `source_name` stands for the file name in messages.
CaseConfig parse_case_string(const std::string& text, const std::string& source_name,
                             const std::vector<std::string>& overrides = {});

/// The resolved case (every key, defaults filled) as TOML text that read_case_file accepts and
/// that reproduces the same CaseConfig.
std::string resolved_case_toml(const CaseConfig& config);

/// A stable 64-bit hash (hex) of the resolved case, for summary.json and checkpoints.
std::string case_hash(const CaseConfig& config);

/// Hash of the case with the keys that a restart may change (end_time, vtk_interval,
/// write_markers, checkpoint intervals) neutralised: a checkpoint restarts only a case with the
/// same restart hash.
std::string restart_hash(const CaseConfig& config);

/// The resolved case with those keys neutralised: the text restart_hash hashes. A checkpoint
/// stores it, so that a refused restart can name the keys that differ.
std::string restart_case_toml(const CaseConfig& config);

/// The keys whose values differ between two resolved-case texts, as "section.key" ("wall[2].box"
/// for the third [[wall]]), each with both values: "case.name: \"a\" -> \"b\"". Keys present in
/// only one text show "(absent)" for the other. Comment lines are ignored.
std::vector<std::string> differing_keys(const std::string& before, const std::string& after);

} // namespace isph::io
