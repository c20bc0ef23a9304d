# Reports and snapshots of runs (issue 5): capture a run, draw its figures and scenes, write the
# report folder or one inlined HTML page; the `snapshot` and `report` commands.
add_library(auvtune_report STATIC capture.cpp report.cpp report_command.cpp)
target_include_directories(auvtune_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_report PUBLIC auvtune_scene auvtune_plot auvtune_cli auvtune_version)
