add_subdirectory(models)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(proto)
