// The mean-field model (core/meanfield/mean_field.h) as a session engine: CVODE
// advanced step by step on the session's worker thread, samples every
// `sample_every` tau_s; R_MF (or eta) and r can change while it runs (the
// model is rebuilt and CVODE restarted from the current state).
#pragma once

#include <memory>
#include <string>

#include "core/meanfield/mean_field.h"
#include "server/sessions/session_engine.h"

namespace gran {

/// A session's config document (no "model" key needed) to the model's
/// parameters; throws FieldError naming the key.
MeanFieldParams meanfield_session_params(const nlohmann::json& config);
std::unique_ptr<SessionEngine> make_meanfield_engine(const EngineSpec& spec);
std::unique_ptr<SessionEngine> load_meanfield_engine(const EngineSpec& spec,
                                                     const std::string& saved);

}  // namespace gran
