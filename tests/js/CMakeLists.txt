# proto/openapi.yaml validated by @apidevtools/swagger-parser (package.json; deploy/install-deps.sh
# runs npm ci): the OpenAPI 3.1 schema and every referenced JSON Schema file.
find_program(SPARSEVIEW_NODE node)
add_test(NAME openapi_swagger_parser
         COMMAND ${SPARSEVIEW_NODE} ${PROJECT_SOURCE_DIR}/tests/js/validate_openapi.mjs
                 ${PROJECT_SOURCE_DIR}/proto/openapi.yaml
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(openapi_swagger_parser PROPERTIES TIMEOUT 60)
