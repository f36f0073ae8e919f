#common / kinematics — arm kinematics(paper §3.2.2, Eqs.(1)–(8)) in Eigen.
oldex_library(oldex_kinematics SOURCES arm.cc DEPS Eigen3::Eigen)
