find_library(CMOCKA_LIB cmocka REQUIRED)
set(KIRE_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Shared real test data")

function(kire_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE kire ${CMOCKA_LIB})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE KIRE_SHARED_DATA="${KIRE_SHARED_DATA}"
                             KIRE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

kire_test(test_nn_ops)
kire_test(test_tflite)
