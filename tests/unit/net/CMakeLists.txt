oldex_test(net_channel_test SOURCES channel_test.cc DEPS oldex_net LABELS unit)
