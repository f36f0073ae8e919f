oldex_test(oldex_motion_test SOURCES track_test.cc sequencer_test.cc
           DEPS oldex_motion oldex_camera LABELS unit)
