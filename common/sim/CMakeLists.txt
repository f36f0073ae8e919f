#common / sim — the virtual robot : renders sticker images from joint angles.
oldex_library(oldex_sim SOURCES virtual_robot.cc DEPS oldex_stickers opencv_core opencv_imgproc)
