# common/stickers — the paper's coloured stickers: the virtual robot paints them, vision finds them.
oldex_library(oldex_stickers SOURCES stickers.cc)
