oldex_executable(oldexctl
  SOURCES main.cc iti_command.cc replay_command.cc simulate_command.cc experiment_command.cc
    paper_experiments.cc
  DEPS oldex_iti oldex_iti_proto oldex_dataset oldex_oldex oldex_behavior CLI11::CLI11)
