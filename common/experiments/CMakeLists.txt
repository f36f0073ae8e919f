# common/experiments — the research harness: the paper's data simulator, benchmark streams with
# known change points, OLDEX driven over them and scored, the classic drift detectors, and the
# studies behind `oldexctl simulate`, `stream` and `experiment` (docs/streams.md, docs/oldex.md).
# Nothing the server or a robot runs links it.
oldex_library(
  oldex_experiments
  SOURCES simulator.cc streams.cc detectors.cc study.cc paper_experiments.cc sensitivity_study.cc
  DEPS oldex_context oldex_behavior oldex_iti oldex_util absl::str_format)
