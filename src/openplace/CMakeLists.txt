# Stages, lowest first. A stage links only to the stages above it in this list
# (see docs/ARCHITECTURE.md).
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(synth)
add_subdirectory(segment)
add_subdirectory(plans)
add_subdirectory(snap)
add_subdirectory(encode)
add_subdirectory(detect)
add_subdirectory(eval)
add_subdirectory(select)
add_subdirectory(cli)
