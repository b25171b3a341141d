# gran_sessions: what granserve holds between requests. No HTTP: errors are
# domain errors (server/io/errors.h) that server/http maps to statuses.
add_library(gran_sessions STATIC
  sample_series.cpp
  session_engine.cpp
  mean_field_engine.cpp
  session.cpp
  session_document.cpp
  checkpoints.cpp
  replay.cpp
  row_store.cpp
  session_manager.cpp
  disk_limit.cpp
  analysis_tasks.cpp
  session_analysis.cpp
  job_files.cpp
  phase_jobs.cpp
  sweep_jobs.cpp
)
target_link_libraries(gran_sessions PUBLIC gran_sweep gran_io granular_core PRIVATE gran_warnings)
gran_layer(gran_sessions server/sessions
  ALLOW core/util core/edmd core/meanfield core/analysis server/io server/sweep FORBID ${GRAN_IO_FORBID})
