// JSON <-> mean-field parameters, phase sweeps and their results. Strict:
// unknown keys are errors naming the key; values are range-checked by the
// core validate() and reported by field name.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/meanfield/mean_field.h"
#include "core/meanfield/mean_field_analysis.h"
#include "core/meanfield/phase_diagram.h"

namespace gran {

/// A "meanfield" document (preset or config) to parameters. Throws FieldError
/// naming the key: unknown keys, wrong types, and every issue of validate().
/// "R_MF" and "eta" exclude each other (set the other to null).
MeanFieldParams mean_field_params_from_json(const nlohmann::json& doc);
nlohmann::json mean_field_params_to_json(const MeanFieldParams& p);

/// The document plus its "sweep" object (required) to a phase sweep.
PhaseSweep phase_sweep_from_json(const nlohmann::json& doc);

/// Validates a "meanfield" document completely (params, and sweep if present).
void validate_mean_field_document(const nlohmann::json& doc);

/// The NDJSON output line of one state: {"t", "n": [[..]], "T": [[..]]}.
nlohmann::ordered_json mean_field_state_json(const MeanFieldModel& model, double t, const double* y);
/// The summary object of a classified run.
nlohmann::ordered_json regime_summary_json(const MeanFieldModel& model, const RegimeResult& r);
/// A fixed point: {"n", "T", "symmetric", "stable", "residual", "eigenvalues"}.
nlohmann::ordered_json fixed_point_json(const MeanFieldModel& model, const FixedPoint& fp);
/// The whole diagram.
nlohmann::ordered_json phase_diagram_json(const PhaseDiagram& d);
/// What `gransim phase` writes and GET /api/phase-diagrams/{id} gives once
/// done: phase_diagram_json() plus "preset" (when not empty) and the
/// document's "figure" (when it has one).
nlohmann::ordered_json phase_document_json(const PhaseDiagram& d, const std::string& preset,
                                           const nlohmann::json& doc);

}  // namespace gran
