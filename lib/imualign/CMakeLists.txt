# Stages depend downward only: core <- geometry <- {calibration, models, evaluation, simulation, orientation};
# stats and formats (foreign file readers) need only core; pipeline composes the numerical stages; io and report sit at the edges.
imualign_stage(core DEPS Eigen3::Eigen fmt::fmt)
# Eigen's small decompositions (30-odd s of compiler time) in a translation unit of their own: it builds beside the
# other files, and a change to another core file does not recompile it.
set_source_files_properties(core/small_decompositions.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
imualign_stage(formats DEPS imualign::core)
# matio is an implementation detail of formats/is2b.cpp (no matio type appears in a formats header), which loads it
# on first use: its header is needed here, the library is not linked (lib/cmake/ImualignDependencies.cmake).
target_include_directories(imualign_formats PRIVATE ${MATIO_INCLUDE_DIRS})
set_source_files_properties(formats/is2b.cpp PROPERTIES
                            COMPILE_DEFINITIONS "IMUALIGN_MATIO_SONAME=\"${IMUALIGN_MATIO_SONAME}\"")
target_link_libraries(imualign_formats PRIVATE ${CMAKE_DL_LIBS})
imualign_stage(geometry DEPS imualign::core)
imualign_stage(calibration DEPS imualign::geometry)
imualign_stage(models DEPS imualign::geometry NLopt::nlopt_cxx)
imualign_stage(evaluation DEPS imualign::geometry)
imualign_stage(simulation DEPS imualign::geometry)
imualign_stage(orientation DEPS imualign::geometry)
imualign_stage(stats DEPS imualign::core Boost::headers)
imualign_stage(pipeline DEPS imualign::calibration imualign::models imualign::evaluation imualign::orientation Threads::Threads)
imualign_stage(sweep DEPS imualign::pipeline imualign::simulation)
imualign_stage(io DEPS imualign::formats imualign::sweep imualign::pipeline imualign::simulation imualign::stats yaml-cpp nlohmann_json::nlohmann_json)
imualign_stage(report DEPS imualign::io imualign::stats yaml-cpp nlohmann_json::nlohmann_json PkgConfig::PLPLOT)

# The configuration the binary needs is compiled into it; files only override (docs/reliability.md).
imualign_embed_text(imualign_report SYMBOL imualign::report::embedded_paper_values_yaml
                    INPUT ${PROJECT_SOURCE_DIR}/config/paper-values.yaml)
imualign_embed_text(imualign_io SYMBOL imualign::embedded_analysis_yaml
                    INPUT ${PROJECT_SOURCE_DIR}/config/analysis.yaml)
