oldex_executable(oldexctl
  SOURCES main.cc iti_command.cc replay_command.cc simulate_command.cc stream_command.cc experiment_command.cc
    tree_output.cc
    paper_experiments.cc sensitivity_study.cc server_commands.cc
  DEPS oldex_client_connection oldex_iti oldex_iti_proto oldex_dataset oldex_api_queries oldex_oldex oldex_simulator oldex_streams oldex_study oldex_api_proto oldex_net CLI11::CLI11)
oldex_use_allocator(oldexctl)
