# Reports and snapshots of runs (issue 5): capture a run, draw its figures and scenes, write the
# report folder or one inlined HTML page. The `snapshot` and `report` commands are in app/.
add_library(auvtune_report STATIC capture.cpp report.cpp tune_section.cpp analysis_figures.cpp)
target_include_directories(auvtune_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(auvtune_report PUBLIC auvtune_scene auvtune_plot auvtune_io auvtune_version)
# The tune folder's file names and format (tuner.hpp) and its line reader: the tuning section
# reads what the tuner wrote by the same definitions.
target_link_libraries(auvtune_report PRIVATE auvtune_studies)
