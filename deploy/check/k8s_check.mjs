// Offline check of the Kubernetes manifests (deploy/k8s), for CI without a cluster:
//  1. `kubectl kustomize` renders each directory given (the overlays, the adapter rule);
//  2. every rendered object is validated by kubernetes-models' validator for its apiVersion and
//     kind (the Kubernetes OpenAPI schema compiled with AJV: required fields, types, formats such
//     as quantities, enums); an apiVersion/kind it has no model for is an error;
//  3. strict: the AJV schemas allow unknown fields (as the API server's non-strict decoding
//     does, silently dropping them), so every object is also type-checked as a literal of the
//     models' TypeScript interface by the TypeScript compiler, whose excess-property check
//     rejects any field the schema does not have (a misspelt `livenesProbe` would otherwise be
//     accepted and ignored);
//  4. the deployment's own rules (what README "Deploy" promises): probes on /healthz and
//     /readyz, a grace period longer than preStop sleep + --drain-timeout, requests = limits and
//     LP_NUM_THREADS = the CPU limit on CPU nodes, a GPU limit with toleration and node selector
//     (and no NVIDIA_VISIBLE_DEVICES of its own) on GPU nodes, memory limit >= --max-scene-memory + the stated overhead, and an HPA whose
//     pods metric is the one the prometheus-adapter rule serves.
// --self-test: breaks rendered objects on purpose (unknown field, wrong type, missing required
// field, bad quantity, broken rules) and fails unless each one is caught.
// Usage: node k8s_check.mjs [--self-test] DIR...
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { createRequire } from "node:module";
import { fileURLToPath } from "node:url";
import ts from "typescript";
import YAML from "yaml";

const require = createRequire(import.meta.url);
const here = path.dirname(fileURLToPath(import.meta.url));

// The fixed memory a replica needs beyond --max-scene-memory (MiB): measured by
// bench/serve_memory.sh, stated in README "Deploy".
const kOverheadMiB = 384;

function render(dir) {
  const out = execFileSync("kubectl", ["kustomize", dir], { encoding: "utf8" });
  return YAML.parseAllDocuments(out).map((d) => {
    if (d.errors.length) throw new Error(`${dir}: ${d.errors[0].message}`);
    return { source: dir, object: d.toJSON() };
  });
}

// "apps/v1" + "Deployment" -> the model's module path, or null when the package has none.
function modelPath(apiVersion, kind) {
  if (typeof apiVersion !== "string" || typeof kind !== "string") return null;
  const rel = `kubernetes-models/${apiVersion}/${kind}`;
  try {
    require.resolve(rel);
    return rel;
  } catch {
    return null;
  }
}

function name(item) {
  const o = item.object;
  return `${item.source}: ${o?.kind}/${o?.metadata?.name}`;
}

// Schema validation (AJV) of each object; returns error strings.
function validateSchemas(items) {
  const errors = [];
  for (const item of items) {
    const o = item.object;
    const mod = modelPath(o?.apiVersion, o?.kind);
    if (!mod) {
      errors.push(`${name(item)}: no schema for apiVersion ${o?.apiVersion}, kind ${o?.kind}`);
      continue;
    }
    const Model = require(mod)[o.kind];
    try {
      new Model(o).validate();
    } catch (e) {
      errors.push(`${name(item)}: ${e.message}`);
    }
  }
  return errors;
}

// Unknown fields: one TypeScript declaration per object, compiled with the models' interfaces.
// `sets` are lists of objects checked independently (the self-test's mutated copies) in one
// compilation, which is most of this check's time; returns one list of error strings per set.
function checkUnknownFieldsOfSets(sets) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "sv-k8s-check-"));
  const file = path.join(dir, "objects.ts");
  const lines = [];
  const lineOf = [];
  const aliases = new Map();  // "module#kind" -> the imported type's alias.
  const typeOf = (o) => {
    const mod = modelPath(o?.apiVersion, o?.kind);
    if (!mod) return null;
    const key = `${mod}#${o.kind}`;
    if (!aliases.has(key)) {
      const alias = `T${aliases.size}`;
      aliases.set(key, alias);
      lines.push(`import type { I${o.kind} as ${alias} } from ${JSON.stringify(require.resolve(mod).replace(/\.js$/, ""))};`);
    }
    return aliases.get(key);
  };
  const declarations = [];
  sets.forEach((items, s) =>
    items.forEach((item, i) => {
      const type = typeOf(item.object);
      if (type) declarations.push({ set: s, item, text: `export const o${s}_${i}: ${type} = ${JSON.stringify(item.object)};` });
    }),
  );
  for (const d of declarations) {
    lineOf[lines.length] = d;
    lines.push(d.text);
  }
  fs.writeFileSync(file, lines.join("\n") + "\n");
  const program = ts.createProgram([file], {
    noEmit: true,
    strict: true,
    skipLibCheck: true,
    target: ts.ScriptTarget.ES2020,
    module: ts.ModuleKind.CommonJS,
    moduleResolution: ts.ModuleResolutionKind.Node10,
    types: [],
  });
  const errors = sets.map(() => []);
  for (const d of ts.getPreEmitDiagnostics(program)) {
    const text = ts.flattenDiagnosticMessageText(d.messageText, " ");
    const { line, character } =
      d.file && path.resolve(d.file.fileName) === path.resolve(file)
        ? d.file.getLineAndCharacterOfPosition(d.start ?? 0)
        : { line: -1, character: 0 };
    const decl = lineOf[line];
    if (!decl) {
      for (const e of errors) e.push(`type check: ${text}`);  // Not about one object: every set.
      continue;
    }
    // The JSON path to the offending field: the keys still open at that column.
    const prefix = lines[line].slice(lines[line].indexOf("= ") + 2, character);
    errors[decl.set].push(`${name(decl.item)}: ${text} (in ${jsonPath(prefix)})`);
  }
  fs.rmSync(dir, { recursive: true, force: true });
  return errors;
}

// The object a position in a JSON text lies in: ".spec.template.spec.containers[0]".
function jsonPath(prefix) {
  const stack = [];
  let key = null;
  let inString = false;
  let str = "";
  let expectKey = false;
  for (let i = 0; i < prefix.length; ++i) {
    const c = prefix[i];
    if (inString) {
      if (c === "\\") {
        str += prefix[++i];
      } else if (c === '"') {
        inString = false;
        if (expectKey) key = str;
      } else {
        str += c;
      }
      continue;
    }
    if (c === '"') {
      inString = true;
      str = "";
    } else if (c === "{") {
      stack.push({ key, array: false });
      expectKey = true;
    } else if (c === "[") {
      stack.push({ key, array: true, index: 0 });
      expectKey = false;
    } else if (c === "}" || c === "]") {
      stack.pop();
    } else if (c === ":") {
      expectKey = false;
    } else if (c === ",") {
      const top = stack[stack.length - 1];
      if (top?.array) ++top.index;
      expectKey = !top?.array;
    }
  }
  let p = "";
  for (let i = 1; i < stack.length; ++i) {
    const k = stack[i].key;
    const parent = stack[i - 1];
    p += parent.array ? `[${parent.index}]` : `.${k}`;
  }
  const top = stack[stack.length - 1];
  if (top?.array) p += `[${top.index}]`;
  return p || ".";
}

const kMiB = { Ki: 1 / 1024, Mi: 1, Gi: 1024, Ti: 1024 * 1024 };
function mebibytes(q) {
  const m = /^([0-9.]+)(Ki|Mi|Gi|Ti)?$/.exec(String(q));
  if (!m) return NaN;
  return Number(m[1]) * (m[2] ? kMiB[m[2]] : 1 / (1024 * 1024));
}
function cores(q) {
  const m = /^([0-9.]+)(m)?$/.exec(String(q));
  return m ? Number(m[1]) / (m[2] ? 1000 : 1) : NaN;
}
function flag(args, flagName) {
  for (let i = 0; i < args.length; ++i) {
    if (args[i] === flagName) return args[i + 1];
    if (args[i].startsWith(flagName + "=")) return args[i].slice(flagName.length + 1);
  }
  return undefined;
}

// The rules this deployment promises; returns error strings.
function checkRules(items) {
  const errors = [];
  const adapterMetrics = new Set();
  const hpaMetrics = [];
  for (const item of items) {
    const o = item.object;
    const where = name(item);
    if (o?.kind === "ConfigMap" && o.data?.["config.yaml"]) {
      let config;
      try {
        config = YAML.parse(o.data["config.yaml"]);
      } catch (e) {
        errors.push(`${where}: config.yaml is not YAML: ${e.message}`);
        continue;
      }
      const allowed = new Set(["seriesQuery", "seriesFilters", "resources", "name", "metricsQuery"]);
      for (const [i, rule] of (config?.rules ?? []).entries()) {
        for (const k of Object.keys(rule)) if (!allowed.has(k)) errors.push(`${where}: rules[${i}] has unknown key ${k}`);
        for (const k of ["seriesQuery", "resources", "name", "metricsQuery"])
          if (!(k in rule)) errors.push(`${where}: rules[${i}] lacks ${k}`);
        const ov = rule.resources?.overrides ?? {};
        if (ov.pod?.resource !== "pod" || ov.namespace?.resource !== "namespace")
          errors.push(`${where}: rules[${i}] must map the pod and namespace labels to their resources`);
        if (!/<<\.Series>>/.test(rule.metricsQuery ?? "") || !/<<\.LabelMatchers>>/.test(rule.metricsQuery ?? ""))
          errors.push(`${where}: rules[${i}].metricsQuery must use <<.Series>> and <<.LabelMatchers>>`);
        if (rule.name?.as) adapterMetrics.add(rule.name.as);
      }
      if (!config?.rules?.length) errors.push(`${where}: config.yaml has no rules`);
    }
    if (o?.kind === "HorizontalPodAutoscaler") {
      for (const m of o.spec?.metrics ?? []) if (m.type === "Pods") hpaMetrics.push([where, m.pods?.metric?.name]);
      if (!(o.spec?.behavior?.scaleDown?.stabilizationWindowSeconds > 0))
        errors.push(`${where}: scaleDown needs a stabilization window (warm replicas are kept)`);
    }
    if (o?.kind !== "Deployment") continue;
    const pod = o.spec?.template?.spec ?? {};
    const c = (pod.containers ?? []).find((x) => x.name === "sparseview");
    if (!c) {
      errors.push(`${where}: no container named sparseview`);
      continue;
    }
    const args = c.args ?? [];
    const env = Object.fromEntries((c.env ?? []).map((e) => [e.name, e.value]));
    if (c.startupProbe?.httpGet?.path !== "/healthz") errors.push(`${where}: startupProbe must GET /healthz`);
    if (c.livenessProbe?.httpGet?.path !== "/healthz") errors.push(`${where}: livenessProbe must GET /healthz`);
    if (c.readinessProbe?.httpGet?.path !== "/readyz") errors.push(`${where}: readinessProbe must GET /readyz`);
    const sleep = c.lifecycle?.preStop?.sleep?.seconds;
    const drain = Number(flag(args, "--drain-timeout") ?? 30);
    if (!(sleep > 0)) errors.push(`${where}: preStop must sleep (endpoints are removed meanwhile)`);
    if (!(pod.terminationGracePeriodSeconds > (sleep ?? 0) + drain))
      errors.push(`${where}: terminationGracePeriodSeconds ${pod.terminationGracePeriodSeconds} must exceed preStop ${sleep} s + --drain-timeout ${drain} s`);
    const budget = Number(flag(args, "--max-scene-memory") ?? 2048);
    const limits = c.resources?.limits ?? {};
    const requests = c.resources?.requests ?? {};
    if (!limits.memory) errors.push(`${where}: no memory limit`);
    else if (mebibytes(limits.memory) < budget + kOverheadMiB)
      errors.push(`${where}: memory limit ${limits.memory} is below --max-scene-memory ${budget} MB + ${kOverheadMiB} MiB overhead`);
    const variant = o.metadata?.labels?.["app.kubernetes.io/variant"];
    if (variant === "cpu") {
      for (const r of ["cpu", "memory"])
        if (String(requests[r]) !== String(limits[r])) errors.push(`${where}: requests.${r} ${requests[r]} != limits.${r} ${limits[r]}`);
      if (Number(env.LP_NUM_THREADS) !== cores(limits.cpu))
        errors.push(`${where}: LP_NUM_THREADS ${env.LP_NUM_THREADS} != the CPU limit ${limits.cpu}`);
    } else if (variant === "gpu") {
      if (!(Number(limits["nvidia.com/gpu"]) >= 1)) errors.push(`${where}: no nvidia.com/gpu limit`);
      if (!(pod.tolerations ?? []).some((t) => t.key === "nvidia.com/gpu"))
        errors.push(`${where}: no toleration for the nvidia.com/gpu taint`);
      if (!pod.nodeSelector || !Object.keys(pod.nodeSelector).length) errors.push(`${where}: no node selector`);
      if (!/graphics/.test(env.NVIDIA_DRIVER_CAPABILITIES ?? ""))
        errors.push(`${where}: NVIDIA_DRIVER_CAPABILITIES must include graphics (EGL)`);
      // The device plugin says which GPU the pod got; "all" would expose every GPU of the node.
      if ("NVIDIA_VISIBLE_DEVICES" in env)
        errors.push(`${where}: NVIDIA_VISIBLE_DEVICES must be left to the device plugin`);
    } else {
      errors.push(`${where}: label app.kubernetes.io/variant must be cpu or gpu`);
    }
  }
  if (adapterMetrics.size)
    for (const [where, metric] of hpaMetrics)
      if (!adapterMetrics.has(metric)) errors.push(`${where}: pods metric ${metric} is not served by the adapter rule`);
  return errors;
}

function checkAll(items, unknownFieldErrors = checkUnknownFieldsOfSets([items])[0]) {
  return [...validateSchemas(items), ...unknownFieldErrors, ...checkRules(items)];
}

// Mutations that must each be caught.
function selfTest(items) {
  const clone = () => items.map((i) => ({ source: i.source, object: structuredClone(i.object) }));
  const deployment = (objs) => objs.find((i) => i.object.kind === "Deployment").object;
  const gpuDeployment = (objs) =>
    objs.find((i) => i.object.kind === "Deployment" && i.object.metadata?.labels?.["app.kubernetes.io/variant"] === "gpu").object;
  const mutations = [
    ["unknown field in a container", (o) => (deployment(o).spec.template.spec.containers[0].livenesProbe = {})],
    ["unknown field at the top of a spec", (o) => (deployment(o).spec.replica = 3)],
    ["wrong type", (o) => (deployment(o).spec.replicas = "two")],
    ["missing required field", (o) => delete deployment(o).spec.selector],
    ["bad quantity", (o) => (deployment(o).spec.template.spec.containers[0].resources.limits.cpu = "two")],
    ["unknown kind", (o) => (o[0].object.kind = "Deploymnt")],
    ["grace period too short", (o) => (deployment(o).spec.template.spec.terminationGracePeriodSeconds = 10)],
    ["readiness on /healthz", (o) => (deployment(o).spec.template.spec.containers[0].readinessProbe.httpGet.path = "/healthz")],
    ["every GPU of the node", (o) => gpuDeployment(o).spec.template.spec.containers[0].env.push({ name: "NVIDIA_VISIBLE_DEVICES", value: "all" })],
    ["memory limit below the budget", (o) => (deployment(o).spec.template.spec.containers[0].resources.limits.memory = "512Mi")],
  ];
  const failures = [];
  const mutated = mutations.map(([, mutate]) => {
    const objs = clone();
    mutate(objs);
    return objs;
  });
  const unknown = checkUnknownFieldsOfSets([items, ...mutated]);
  const clean = checkAll(items, unknown[0]);
  if (clean.length) failures.push(`the unmodified objects do not pass: ${clean.join("; ")}`);
  for (const [m, [what]] of mutations.entries()) {
    const errors = checkAll(mutated[m], unknown[m + 1]);
    if (!errors.length) failures.push(`not caught: ${what}`);
    else console.log(`caught ${what}: ${errors[0]}`);
  }
  return failures;
}

const argv = process.argv.slice(2);
const self = argv[0] === "--self-test";
const dirs = self ? argv.slice(1) : argv;
if (!dirs.length) {
  console.error("usage: node k8s_check.mjs [--self-test] DIR...");
  process.exit(2);
}
// All directories at once: the HPAs' pods metric is checked against the adapter rule.
const items = dirs.flatMap(render);
const errors = self ? selfTest(items) : checkAll(items);
for (const e of errors) console.error(`k8s_check: ${e}`);
for (const dir of dirs) {
  const kinds = items.filter((i) => i.source === dir).map((i) => i.object.kind);
  console.log(`k8s_check: ${dir}: ${kinds.length} objects (${kinds.join(", ")})`);
}
console.log(`k8s_check: ${self ? "self-test " : ""}${errors.length ? "FAILED" : "ok"}`);
process.exit(errors.length ? 1 : 0);
