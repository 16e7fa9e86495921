// Validates proto/openapi.yaml with @apidevtools/swagger-parser: the document against the
// OpenAPI 3.1 schema, every $ref (the JSON Schema files beside it) resolved and dereferenced.
// Run by CTest (tests/js/CMakeLists.txt): node tests/js/validate_openapi.mjs proto/openapi.yaml
import SwaggerParser from '@apidevtools/swagger-parser';

const file = process.argv[2];
if (!file) {
  console.error('usage: node validate_openapi.mjs OPENAPI.yaml');
  process.exit(2);
}
try {
  const api = await SwaggerParser.validate(file);
  const paths = Object.keys(api.paths);
  const operations = paths.reduce((n, p) => n + Object.keys(api.paths[p]).filter(
      k => ['get', 'put', 'post', 'delete', 'patch'].includes(k)).length, 0);
  if (!api.openapi.startsWith('3.1')) throw new Error(`openapi is ${api.openapi}, not 3.1`);
  console.log(`${file}: valid OpenAPI ${api.openapi}, ${paths.length} paths, ${operations} ` +
              `operations, every $ref resolved`);
} catch (e) {
  console.error(`${file}: INVALID: ${e.message}`);
  process.exit(1);
}
