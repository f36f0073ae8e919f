oldex_executable(oldexctl
  SOURCES main.cc iti_command.cc replay_command.cc simulate_command.cc stream_command.cc experiment_command.cc
    tree_output.cc server_call.cc chain_output.cc server_commands.cc session_commands.cc context_commands.cc
    classify_command.cc robot_commands.cc token_commands.cc
  DEPS oldex_client_connection oldex_iti oldex_iti_proto oldex_dataset oldex_api_queries oldex_context oldex_experiments oldex_api_proto oldex_net CLI11::CLI11)
oldex_use_allocator(oldexctl)
