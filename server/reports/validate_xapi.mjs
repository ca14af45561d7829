// Checks xAPI statements with Learning Locker's validator (@learninglocker/xapi-validation,
// pinned in client/package.json; `cd client && npm ci` installs it): what a learning record
// store would refuse (docs/decisions/reports.md).
// Usage: node server/reports/validate_xapi.mjs [FILE]   (no FILE or "-": standard input)
// Input: one statement or a JSON list of them. Output: a JSON list of
// {"index", "id", "problems": [{"path", "type", "data"}]} for the statements with problems.
// Exit status: 0 all valid, 1 some statement is not, 2 the input is not JSON or no statement.
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const require = createRequire(join(ROOT, 'client', 'package.json'));
const validate = require('@learninglocker/xapi-validation').default;

function fail(message) {
  process.stderr.write(`validate_xapi: ${message}\n`);
  process.exit(2);
}

const source = process.argv[2] && process.argv[2] !== '-' ? process.argv[2] : 0;
let input;
try {
  input = JSON.parse(readFileSync(source, 'utf8'));
} catch (error) {
  fail(`cannot read statements from ${source === 0 ? 'standard input' : source}: ${error.message}`);
}
const statements = Array.isArray(input) ? input : [input];
if (statements.length === 0) fail('no statement to check');

const invalid = [];
statements.forEach((statement, index) => {
  const warnings = validate(statement);
  if (warnings.length === 0) return;
  const problems = warnings.map((w) => ({ path: w.path.join('.'), type: w.typeName ?? w.name, data: w.data }));
  invalid.push({ index, id: statement?.id ?? null, problems });
});
process.stdout.write(`${JSON.stringify(invalid, null, 1)}\n`);
process.exitCode = invalid.length === 0 ? 0 : 1;
