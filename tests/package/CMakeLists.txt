# The exported package: install into a scratch prefix, build and run a consumer project with
# find_package(exohil), run an installed tool on the installed configuration.
add_test(NAME exo_package_install_and_consume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_and_consume.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(exo_package_install_and_consume PROPERTIES LABELS "unit" TIMEOUT 600)
