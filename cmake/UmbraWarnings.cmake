# One interface target that carries the project's warning and sanitizer flags.
add_library(umbra_options INTERFACE)
target_compile_options(umbra_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion
                       -Wnon-virtual-dtor)
if(UMBRA_WERROR)
  target_compile_options(umbra_options INTERFACE -Werror)
endif()
if(UMBRA_SANITIZE)
  target_compile_options(umbra_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(umbra_options INTERFACE -fsanitize=address,undefined)
endif()
