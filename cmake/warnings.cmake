# Compiler warnings and sanitizers shared by every tempomesh target.
add_library(tempomesh_options INTERFACE)
target_compile_options(tempomesh_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
if(TEMPOMESH_STRICT)
  target_compile_options(tempomesh_options INTERFACE -Werror)
endif()
if(TEMPOMESH_SANITIZE)
  target_compile_options(tempomesh_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(tempomesh_options INTERFACE -fsanitize=address,undefined)
endif()
