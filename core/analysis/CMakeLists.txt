# gran_analysis: occupation series, residence times, spectra, regimes, fits, profiles.
add_library(gran_analysis STATIC
  calibration.cpp
  chi_square.cpp
  control_parameter.cpp
  distribu_analysis.cpp
  full_empty.cpp
  krouskop_talbot.cpp
  occupation_series.cpp
  paper_numbers.cpp
  profile_record.cpp
  profiles.cpp
  recorded_run.cpp
  regime.cpp
  residence.cpp
  scorecard.cpp
  spectrum.cpp
  sweep_record.cpp
  velocity_fit.cpp
)
target_link_libraries(gran_analysis PUBLIC gran_edmd gran_util
  PRIVATE gran_warnings PkgConfig::FFTW3 ${GRAN_FFTW3_THREADS})
gran_layer(gran_analysis core/analysis ALLOW core/util core/edmd FORBID ${GRAN_CORE_FORBID})
