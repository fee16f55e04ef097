# core/: the Qt-free libraries, one per subsystem.
add_subdirectory(base)
add_subdirectory(phonetics)
add_subdirectory(labels)
add_subdirectory(plot)
add_subdirectory(corpus)
add_subdirectory(media)
add_subdirectory(session)
add_subdirectory(speech)
