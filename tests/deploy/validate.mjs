// Static checks of deploy/: every file parsed and validated against the
// schema of what reads it, plus the project's own rules. Run by
// tests/deploy/static_test.sh (ctest: deploy_static).
//
//   node tests/deploy/validate.mjs [--kustomize-cmd "kubectl kustomize"]
//   node tests/deploy/validate.mjs --write-gateway-configmap
//   node tests/deploy/validate.mjs --repo COPY [--only k8s,compose,docker,grafana]
//
// - Kubernetes: the base and every overlay rendered as kustomize would
//   (render below: resources, namespace, labels, images, strategic-merge and
//   JSON 6902 patches); each object validated by kubernetes-models (types,
//   required fields, enums, formats) and checked for unknown fields against
//   the same package's type declarations (what `kubectl apply
//   --validate=strict` refuses); then the deployment's own rules (probes,
//   drain timing, ports, resources). With --kustomize-cmd, the real
//   kustomize's output must equal ours, object by object.
// - Compose: interpolated like `docker compose`, validated against the
//   compose-spec JSON schema (shipped in the dclint package) with ajv, plus
//   rules (files it mounts exist, stop grace period covers the drain).
// - Dockerfile: dockerfile-utils' linter (the one behind VS Code's Docker
//   support) and rules (multi-stage Debian 12, non-root user, health check,
//   STOPSIGNAL).
// - nginx: the gateway ConfigMap carries deploy/nginx/mugl.conf.template
//   byte for byte; the compose nginx and the Kubernetes gateway set exactly
//   the template's variables, and the HTTP/JSON port (--http_address) is
//   carried from the replicas through nginx to the published ports.
// - Grafana and Prometheus: the dashboard's queries name only metrics that
//   server/ops/metrics.cc defines; the scrape config targets the metrics port.
//
// Exit status: 0 when every check passed, 1 otherwise (each failure printed).
import fs from "node:fs";
import path from "node:path";
import { execSync } from "node:child_process";
import { fileURLToPath, pathToFileURL } from "node:url";
import { createRequire } from "node:module";
import YAML from "yaml";

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(import.meta.url);
const modules = path.join(here, "node_modules");

const args = process.argv.slice(2);
const argValue = (name) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : undefined;
};
// --repo DIR: check another tree (the test's mutated copies).
const repo = path.resolve(argValue("--repo") ?? path.join(here, "../.."));
const deploy = path.join(repo, "deploy");

let failures = 0;
let passes = 0;
function fail(where, message) {
  failures++;
  console.log(`FAIL ${where}: ${message}`);
}
function pass(where, message) {
  passes++;
  console.log(`ok   ${where}: ${message}`);
}
function check(cond, where, message) {
  if (cond) pass(where, message);
  else fail(where, message);
  return cond;
}
const rel = (p) => path.relative(repo, p);
// The ${MUGL_...} variables the nginx template uses (envsubst renders them).
const templateVariables = () =>
  [...new Set([...fs.readFileSync(path.join(deploy, "nginx/mugl.conf.template"), "utf8")
    .matchAll(/\$\{(MUGL_[A-Z0-9_]*)\}/g)].map((m) => m[1]))].sort();
const sameList = (a, b) => JSON.stringify([...a].sort()) === JSON.stringify([...b].sort());
const readYamlDocs = (file) =>
  YAML.parseAllDocuments(fs.readFileSync(file, "utf8")).map((d) => {
    if (d.errors.length) throw new Error(`${rel(file)}: ${d.errors[0].message}`);
    return d.toJS();
  }).filter((d) => d !== null && d !== undefined);

// ---------------------------------------------------------------------------
// Gateway ConfigMap <- nginx template.
const templatePath = path.join(deploy, "nginx/mugl.conf.template");
const configMapPath = path.join(deploy, "k8s/base/gateway-configmap.yaml");
const configMapKey = "mugl.conf.template";

if (args.includes("--write-gateway-configmap")) {
  const text = fs.readFileSync(configMapPath, "utf8");
  const head = text.slice(0, text.indexOf(`  ${configMapKey}: |\n`));
  const body = fs.readFileSync(templatePath, "utf8").split("\n");
  if (body[body.length - 1] === "") body.pop();
  const indented = body.map((l) => (l === "" ? "" : "    " + l)).join("\n");
  fs.writeFileSync(configMapPath, `${head}  ${configMapKey}: |\n${indented}\n`);
  console.log(`wrote ${rel(configMapPath)}`);
  process.exit(0);
}

// ---------------------------------------------------------------------------
// A kustomize renderer for the features deploy/k8s uses.
const clusterScoped = new Set([
  "Namespace", "PersistentVolume", "StorageClass", "ClusterRole",
  "ClusterRoleBinding", "CustomResourceDefinition", "PriorityClass",
  "IngressClass", "ValidatingWebhookConfiguration",
  "MutatingWebhookConfiguration",
]);

function resId(o) {
  return `${o.apiVersion}/${o.kind}/${o.metadata?.namespace ?? ""}/${o.metadata?.name}`;
}

function isPlainObject(v) {
  return v !== null && typeof v === "object" && !Array.isArray(v);
}

// Strategic merge, as far as these manifests need it: maps merge, null
// deletes, lists of objects with a "name" merge by name, other lists are
// replaced.
function strategicMerge(base, patch) {
  if (!isPlainObject(base) || !isPlainObject(patch)) return structuredClone(patch);
  const out = structuredClone(base);
  for (const [k, v] of Object.entries(patch)) {
    if (v === null) delete out[k];
    else if (Array.isArray(v) && Array.isArray(out[k]) &&
             v.every((e) => isPlainObject(e) && "name" in e) &&
             out[k].every((e) => isPlainObject(e) && "name" in e)) {
      const merged = out[k].map((e) => structuredClone(e));
      for (const item of v) {
        const i = merged.findIndex((e) => e.name === item.name);
        if (i >= 0) merged[i] = strategicMerge(merged[i], item);
        else merged.push(structuredClone(item));
      }
      out[k] = merged;
    } else if (isPlainObject(v) && isPlainObject(out[k])) {
      out[k] = strategicMerge(out[k], v);
    } else out[k] = structuredClone(v);
  }
  return out;
}

function pointer(doc, p) {
  const parts = p.split("/").slice(1).map((s) => s.replace(/~1/g, "/").replace(/~0/g, "~"));
  const last = parts.pop();
  let parent = doc;
  for (const part of parts) {
    parent = Array.isArray(parent) ? parent[Number(part)] : parent?.[part];
    if (parent === undefined) throw new Error(`path ${p} does not exist`);
  }
  return { parent, last };
}

function jsonPatch(doc, ops) {
  const out = structuredClone(doc);
  for (const op of ops) {
    const { parent, last } = pointer(out, op.path);
    const isArray = Array.isArray(parent);
    const index = last === "-" ? parent.length : Number(last);
    const current = isArray ? parent[index] : parent[last];
    switch (op.op) {
      case "test":
        if (JSON.stringify(current) !== JSON.stringify(op.value)) {
          throw new Error(`test ${op.path}: is ${JSON.stringify(current)}, not ${JSON.stringify(op.value)}`);
        }
        break;
      case "replace":
        if (current === undefined) throw new Error(`replace ${op.path}: missing`);
        if (isArray) parent[index] = op.value; else parent[last] = op.value;
        break;
      case "add":
        if (isArray) parent.splice(index, 0, op.value); else parent[last] = op.value;
        break;
      case "remove":
        if (current === undefined) throw new Error(`remove ${op.path}: missing`);
        if (isArray) parent.splice(index, 1); else delete parent[last];
        break;
      default:
        throw new Error(`unsupported JSON patch op ${op.op}`);
    }
  }
  return out;
}

function matchesTarget(o, t) {
  if (!t) return true;
  const [group, version] = o.apiVersion.includes("/") ? o.apiVersion.split("/") : ["", o.apiVersion];
  return (t.kind === undefined || t.kind === o.kind) &&
         (t.name === undefined || new RegExp(`^(?:${t.name})$`).test(o.metadata?.name)) &&
         (t.group === undefined || t.group === group) &&
         (t.version === undefined || t.version === version) &&
         (t.namespace === undefined || t.namespace === o.metadata?.namespace);
}

function forEachContainer(o, fn) {
  const spec = o.spec?.template?.spec ?? o.spec?.jobTemplate?.spec?.template?.spec ??
               (o.kind === "Pod" ? o.spec : undefined);
  if (!spec) return;
  for (const key of ["initContainers", "containers"]) for (const c of spec[key] ?? []) fn(c);
}

function renderKustomization(dir) {
  const kFile = ["kustomization.yaml", "kustomization.yml", "Kustomization"]
    .map((f) => path.join(dir, f)).find((f) => fs.existsSync(f));
  if (!kFile) throw new Error(`${rel(dir)}: no kustomization.yaml`);
  const k = readYamlDocs(kFile)[0];
  const known = new Set(["apiVersion", "kind", "resources", "namespace", "labels",
                         "images", "patches"]);
  for (const key of Object.keys(k)) {
    if (!known.has(key)) throw new Error(`${rel(kFile)}: field ${key} is not supported by this renderer`);
  }
  let objects = [];
  for (const r of k.resources ?? []) {
    const p = path.resolve(dir, r);
    if (fs.statSync(p).isDirectory()) objects.push(...renderKustomization(p));
    else objects.push(...readYamlDocs(p));
  }
  for (const patch of k.patches ?? []) {
    const text = patch.path ? fs.readFileSync(path.resolve(dir, patch.path), "utf8") : patch.patch;
    const parsed = YAML.parse(text);
    const where = patch.path ?? "inline patch";
    let applied = 0;
    objects = objects.map((o) => {
      if (Array.isArray(parsed)) {
        if (!patch.target || !matchesTarget(o, patch.target)) return o;
        applied++;
        try { return jsonPatch(o, parsed); } catch (e) { throw new Error(`${rel(dir)}: ${where}: ${e.message}`); }
      }
      const target = patch.target ?? { kind: parsed.kind, name: parsed.metadata?.name };
      if (!matchesTarget(o, target)) return o;
      applied++;
      const { apiVersion, kind, metadata, ...rest } = parsed;
      const merged = strategicMerge(o, rest);
      if (metadata?.labels || metadata?.annotations) {
        merged.metadata = strategicMerge(merged.metadata, { labels: metadata.labels, annotations: metadata.annotations });
      }
      return merged;
    });
    if (applied === 0) throw new Error(`${rel(dir)}: ${where} matches no resource`);
  }
  for (const image of k.images ?? []) {
    for (const o of objects) {
      forEachContainer(o, (c) => {
        const m = /^([^@:]+(?::\d+\/[^@:]+)?)(?::([^@]+))?(@.+)?$/.exec(c.image);
        if (!m || m[1] !== image.name) return;
        const name = image.newName ?? m[1];
        const tag = image.digest ? `@${image.digest}` : image.newTag ? `:${image.newTag}` : m[2] ? `:${m[2]}` : "";
        c.image = name + tag;
      });
    }
  }
  for (const set of k.labels ?? []) {
    if (set.includeSelectors || set.includeTemplates) {
      throw new Error(`${rel(kFile)}: labels with includeSelectors/includeTemplates are not supported by this renderer`);
    }
    for (const o of objects) {
      o.metadata = o.metadata ?? {};
      o.metadata.labels = { ...(o.metadata.labels ?? {}), ...set.pairs };
    }
  }
  if (k.namespace) {
    for (const o of objects) {
      if (!clusterScoped.has(o.kind)) o.metadata.namespace = k.namespace;
    }
  }
  return objects;
}

// ---------------------------------------------------------------------------
// Unknown fields: the interface declarations of kubernetes-models.
const typeCache = new Map();

function tokenize(text) {
  const tokens = [];
  const re = /\s+|\/\*[\s\S]*?\*\/|\/\/[^\n]*|("(?:[^"\\]|\\.)*")|([A-Za-z_$][\w$]*)|(-?\d+(?:\.\d+)?)|(\S)/g;
  let m;
  while ((m = re.exec(text))) {
    if (m[1]) tokens.push({ t: "str", v: JSON.parse(m[1]) });
    else if (m[2]) tokens.push({ t: "id", v: m[2] });
    else if (m[3]) tokens.push({ t: "num", v: m[3] });
    else if (m[4]) tokens.push({ t: "p", v: m[4] });
  }
  return tokens;
}

function parseDts(file) {
  if (typeCache.has(file)) return typeCache.get(file);
  const text = fs.readFileSync(file, "utf8");
  const imports = new Map();
  for (const m of text.matchAll(/import \{ ([^}]+) \} from "([^"]+)";/g)) {
    for (const name of m[1].split(",").map((s) => s.trim())) imports.set(name, m[2]);
  }
  const resolveImport = (name) => {
    const from = imports.get(name);
    if (!from) return null;
    const base = from.startsWith(".") ? path.resolve(path.dirname(file), from) : path.join(modules, from);
    return base + ".d.ts";
  };
  const toks = tokenize(text);
  let i = 0;
  const peek = () => toks[i];
  const eat = (v) => {
    const tok = toks[i++];
    if (v !== undefined && tok?.v !== v) throw new Error(`${file}: expected ${v}, got ${tok?.v}`);
    return tok;
  };
  function parsePrimary() {
    const tok = peek();
    if (tok.v === "{") return parseObject();
    if (tok.v === "(") { eat("("); const t = parseType(); eat(")"); return t; }
    eat();
    if (tok.t === "id" && tok.v === "Array" && peek()?.v === "<") {
      eat("<"); const of = parseType(); eat(">");
      return { kind: "array", of };
    }
    if (tok.t === "id" && imports.has(tok.v)) return { kind: "ref", file: resolveImport(tok.v) };
    return { kind: "leaf" };
  }
  function parseType() {
    const parts = [parsePrimary()];
    while (peek()?.v === "[" && toks[i + 1]?.v === "]") { eat("["); eat("]"); parts[parts.length - 1] = { kind: "array", of: parts[parts.length - 1] }; }
    while (peek()?.v === "|") { eat("|"); parts.push(parsePrimary()); }
    const shaped = parts.filter((p) => p.kind !== "leaf");
    return shaped.length === 1 && parts.length === 1 ? shaped[0] : { kind: "leaf" };
  }
  function parseObject() {
    eat("{");
    const props = {};
    let map = null;
    while (peek().v !== "}") {
      if (peek().v === "[") {
        eat("["); eat(); eat(":"); eat(); eat("]"); eat(":");
        map = parseType();
      } else {
        const name = eat().v;
        if (peek().v === "?") eat("?");
        eat(":");
        props[name] = parseType();
      }
      if (peek().v === ";" || peek().v === ",") eat();
    }
    eat("}");
    return map ? { kind: "map", of: map } : { kind: "object", props };
  }
  let result = { kind: "leaf" };
  for (; i < toks.length; i++) {
    if (toks[i].v === "interface" && toks[i - 1]?.v === "export") {
      i += 2;
      if (toks[i].v === "extends") i += 2;
      result = parseObject();
      break;
    }
  }
  typeCache.set(file, result);
  return result;
}

function unknownFields(value, type, where, out) {
  if (type.kind === "ref") return unknownFields(value, parseDts(type.file), where, out);
  if (value === null || value === undefined) return out;
  if (type.kind === "array" && Array.isArray(value)) value.forEach((v, n) => unknownFields(v, type.of, `${where}[${n}]`, out));
  else if (type.kind === "map" && isPlainObject(value)) for (const [k, v] of Object.entries(value)) unknownFields(v, type.of, `${where}.${k}`, out);
  else if (type.kind === "object" && isPlainObject(value)) {
    for (const [k, v] of Object.entries(value)) {
      if (!(k in type.props)) out.push(`${where}.${k}`);
      else unknownFields(v, type.props[k], `${where}.${k}`, out);
    }
  }
  return out;
}

function modelDir(apiVersion) {
  return apiVersion.includes("/") ? apiVersion : `v1`;
}

async function validateK8sObject(o, where) {
  const dir = path.join(modules, "kubernetes-models", modelDir(o.apiVersion));
  const dts = path.join(dir, `${o.kind}.d.ts`);
  if (!fs.existsSync(dts)) {
    fail(where, `kubernetes-models has no ${o.apiVersion} ${o.kind}`);
    return;
  }
  const mod = await import(pathToFileURL(path.join(dir, `${o.kind}.mjs`)).href);
  const Model = mod[o.kind];
  try {
    new Model(o).validate();
  } catch (e) {
    fail(where, `schema: ${e.message.split("\n").slice(0, 3).join("; ")}`);
    return;
  }
  const unknown = unknownFields(o, parseDts(dts), o.kind, []);
  if (unknown.length) fail(where, `unknown fields: ${unknown.join(", ")}`);
  else pass(where, "valid (schema and no unknown fields)");
}

// The deployment's own rules, on a rendered set of objects.
function flagValue(args, name) {
  const a = (args ?? []).find((x) => x.startsWith(`--${name}=`));
  return a === undefined ? undefined : a.slice(name.length + 3);
}

// Whether path `p` is `dir` or inside it.
function within(p, dir) {
  return p !== undefined && dir !== undefined && (p === dir || p.startsWith(dir.replace(/\/+$/, "") + "/"));
}

function quantityBytes(q) {
  const m = /^(\d+(?:\.\d+)?)(Ki|Mi|Gi|Ti|k|M|G|T)?$/.exec(String(q));
  if (!m) return NaN;
  const unit = { Ki: 2 ** 10, Mi: 2 ** 20, Gi: 2 ** 30, Ti: 2 ** 40, k: 1e3, M: 1e6, G: 1e9, T: 1e12 }[m[2]] ?? 1;
  return Number(m[1]) * unit;
}

function cpuCores(q) {
  const s = String(q);
  return s.endsWith("m") ? Number(s.slice(0, -1)) / 1000 : Number(s);
}

function checkK8sRules(objects, name) {
  const where = `k8s ${name}`;
  const by = (kind, n) => objects.find((o) => o.kind === kind && o.metadata.name === n);
  const server = by("Deployment", "mugl-server");
  if (!check(server, where, "has Deployment mugl-server")) return;
  const pod = server.spec.template.spec;
  const c = pod.containers.find((x) => x.name === "mugl-server");
  const a = c.args;
  const grpcPort = Number(flagValue(a, "address")?.split(":").pop());
  const httpPort = Number(flagValue(a, "http_address")?.split(":").pop());
  const drain = Number(flagValue(a, "drain_timeout_s") ?? 30);
  const preStop = c.lifecycle?.preStop?.exec?.command;
  const preStopSleep = preStop?.[0] === "sleep" ? Number(preStop[1]) : 0;
  check(flagValue(a, "admin_address")?.startsWith("127.0.0.1:"), where, "ModelAdmin listens on loopback only");
  check(!c.ports.some((p) => p.containerPort === Number(flagValue(a, "admin_address")?.split(":").pop())), where, "no container port for ModelAdmin");
  for (const probe of ["startupProbe", "readinessProbe", "livenessProbe"]) {
    check(c[probe]?.grpc?.port === grpcPort, where, `${probe} is a native gRPC probe on the service port ${grpcPort}`);
  }
  check(c.readinessProbe.grpc.service === "mugl.v1.MotionGenerator", where, "readiness asks for mugl.v1.MotionGenerator");
  check(preStopSleep > 0, where, `preStop sleeps ${preStopSleep} s before SIGTERM`);
  check(pod.terminationGracePeriodSeconds >= preStopSleep + drain + 5, where,
        `terminationGracePeriodSeconds ${pod.terminationGracePeriodSeconds} >= preStop ${preStopSleep} + drain ${drain} + 5`);
  const live = c.livenessProbe;
  check(live.periodSeconds * live.failureThreshold > pod.terminationGracePeriodSeconds, where,
        "liveness cannot restart a pod while it drains");
  check(Number(flagValue(a, "max_connection_age_s")) > 0, where, "--max_connection_age_s set, so direct clients rebalance");
  const threads = Number(flagValue(a, "model_threads"));
  check(cpuCores(c.resources.requests.cpu) === threads, where, `requests.cpu ${c.resources.requests.cpu} = --model_threads ${threads}`);
  check(quantityBytes(c.resources.limits.memory) >= quantityBytes(c.resources.requests.memory), where, "memory limit >= request");
  check(!c.resources.limits.cpu, where, "no CPU limit (no throttling of the BLAS threads)");
  check(pod.securityContext.runAsNonRoot && c.securityContext.readOnlyRootFilesystem, where, "non-root, read-only root filesystem");
  // What the pods serve (a model repository, or one checkpoint) is on a
  // volume they mount read-only.
  const repository = flagValue(a, "model_repository");
  const served = repository ?? flagValue(a, "checkpoint");
  const models = c.volumeMounts.find((m) => within(served, m.mountPath));
  check(models?.readOnly, where, `${repository !== undefined ? "model repository" : "checkpoint"} ${served} read from a read-only volume (${models?.mountPath})`);
  const vol = pod.volumes.find((v) => v.name === models?.name);
  check(vol?.persistentVolumeClaim && by("PersistentVolumeClaim", vol.persistentVolumeClaim.claimName), where, "the models volume's claim is in the set");
  if (repository !== undefined) {
    check(Number(flagValue(a, "model_repository_poll_interval_s")) > 0, where,
          "--model_repository_poll_interval_s set explicitly (rollouts converge within two intervals)");
    check(flagValue(a, "checkpoint") === undefined, where, "--model_repository without --checkpoint (the server refuses both)");
  }
  check(server.spec.strategy.rollingUpdate.maxUnavailable === 0, where, "rolling update keeps every pod until its replacement is ready");

  const svc = by("Service", "mugl-server");
  check(svc?.spec.clusterIP === "None", where, "mugl-server Service is headless");
  const adminPort = Number(flagValue(a, "admin_address")?.split(":").pop());
  for (const s of objects.filter((o) => o.kind === "Service")) {
    check(!s.spec.ports.some((p) => p.port === adminPort || p.targetPort === adminPort), where, `Service ${s.metadata.name} has no admin port`);
  }
  const pdb = by("PodDisruptionBudget", "mugl-server");
  check(pdb && JSON.stringify(pdb.spec.selector.matchLabels) === JSON.stringify(server.spec.selector.matchLabels), where, "PDB selects the server pods");
  const hpa = by("HorizontalPodAutoscaler", "mugl-server");
  check(hpa?.spec.scaleTargetRef.name === "mugl-server" && hpa.spec.metrics.some((m) => m.resource?.name === "cpu"), where, "HPA scales the server on CPU");
  check(hpa && pdb && hpa.spec.minReplicas >= 2, where, "HPA keeps at least 2 pods (so the PDB can let one go)");
  const np = by("NetworkPolicy", "mugl-server");
  const allowedPorts = (np?.spec.ingress ?? []).flatMap((r) => (r.ports ?? []).map((p) => p.port));
  check(np && allowedPorts.length > 0 && !allowedPorts.includes(adminPort) && (np.spec.ingress ?? []).every((r) => r.ports), where,
        `NetworkPolicy admits only ports ${allowedPorts.join(", ")} (not ${adminPort})`);
  // The HTTP/JSON API: on, with a container port, a Service port and a
  // NetworkPolicy rule like gRPC's.
  check(httpPort > 0 && httpPort !== grpcPort && flagValue(a, "http_address").startsWith("0.0.0.0:"), where,
        `--http_address serves HTTP/JSON on port ${httpPort} of the pod`);
  const httpContainerPort = c.ports.find((p) => p.containerPort === httpPort);
  check(httpContainerPort?.name === "http", where, `container port "http" is ${httpPort}`);
  check(svc?.spec.ports.some((p) => p.targetPort === "http" || p.targetPort === httpPort), where,
        "the mugl-server Service carries the HTTP port");
  check(allowedPorts.includes(grpcPort) && allowedPorts.includes(httpPort), where,
        `NetworkPolicy admits the gRPC (${grpcPort}) and HTTP (${httpPort}) ports`);
  for (const o of objects) {
    const sel = o.kind === "Service" ? o.spec.selector
      : o.kind === "PodDisruptionBudget" ? o.spec.selector.matchLabels
      : o.kind === "NetworkPolicy" ? o.spec.podSelector.matchLabels : undefined;
    if (!sel) continue;
    const pods = objects.filter((d) => d.kind === "Deployment" &&
      Object.entries(sel).every(([k, v]) => d.spec.template.metadata.labels?.[k] === v));
    check(pods.length === 1, where, `${o.kind} ${o.metadata.name} selects the pods of one Deployment (${pods.map((d) => d.metadata.name).join(", ")})`);
  }
  const gw = by("Deployment", "mugl-gateway");
  const cm = by("ConfigMap", "mugl-gateway-nginx");
  if (check(gw && cm, where, "has the nginx gateway and its ConfigMap")) {
    const env = Object.fromEntries(gw.spec.template.spec.containers[0].env.map((e) => [e.name, e.value]));
    check(/resolve/.test(env.MUGL_UPSTREAM_SERVERS) && env.MUGL_UPSTREAM_SERVERS.includes(`mugl-server.$(POD_NAMESPACE).svc`) &&
          env.MUGL_UPSTREAM_SERVERS.includes(`:${grpcPort} `), where, "gateway re-resolves the headless Service on the gRPC port");
    check(/^resolver \S+/.test(env.MUGL_RESOLVER ?? ""), where, "gateway has a resolver");
    check(Number(env.MUGL_LISTEN) === gw.spec.template.spec.containers[0].ports[0].containerPort, where, "gateway listens on its container port");
    const gwPorts = gw.spec.template.spec.containers[0].ports;
    check(/resolve/.test(env.MUGL_HTTP_UPSTREAM_SERVERS) && env.MUGL_HTTP_UPSTREAM_SERVERS.includes(`mugl-server.$(POD_NAMESPACE).svc`) &&
          env.MUGL_HTTP_UPSTREAM_SERVERS.includes(`:${httpPort} `), where, "gateway re-resolves the headless Service on the HTTP port");
    const gwHttp = gwPorts.find((p) => p.name === "http");
    check(gwHttp && Number(env.MUGL_HTTP_LISTEN) === gwHttp.containerPort && gwHttp.containerPort !== Number(env.MUGL_LISTEN), where,
          `gateway listens for HTTP on its container port "http" (${env.MUGL_HTTP_LISTEN})`);
    const gwEnvNames = gw.spec.template.spec.containers[0].env.map((e) => e.name).filter((n) => n.startsWith("MUGL_"));
    check(sameList(gwEnvNames, templateVariables()), where,
          `gateway sets exactly the template variables (${templateVariables().join(", ")}; it sets ${gwEnvNames.join(", ")})`);
    const gwSvc = by("Service", "mugl");
    for (const name of ["grpc", "http"]) {
      check(gwSvc?.spec.ports.some((p) => p.targetPort === name), where, `Service mugl carries the gateway's ${name} port`);
    }
    const gwNp = by("NetworkPolicy", "mugl-gateway");
    const gwAllowed = (gwNp?.spec.ingress ?? []).flatMap((r) => (r.ports ?? []).map((p) => p.port));
    check(gwPorts.every((p) => gwAllowed.includes(p.containerPort)), where,
          `gateway NetworkPolicy admits its ports ${gwPorts.map((p) => p.containerPort).join(", ")}`);
  }
  for (const o of objects) {
    forEachContainer(o, (ct) => {
      check(/:[^/]+$/.test(ct.image) && !ct.image.endsWith(":latest"), where, `${o.metadata.name}/${ct.name} image ${ct.image} has a pinned tag`);
    });
  }
}

// The data-parallel training Job: an Indexed Job of WORLD_SIZE pods, rank =
// completion index, rank 0 reachable through the headless Service.
function checkTrainingRules(objects, name) {
  const where = `k8s ${name}`;
  const job = objects.find((o) => o.kind === "Job");
  if (!check(job, where, "has a Job")) return;
  const spec = job.spec;
  const pod = spec.template.spec;
  const c = pod.containers.find((x) => x.name === "mugl-train");
  if (!check(c, where, "has the mugl-train container")) return;
  const env = Object.fromEntries((c.env ?? []).map((e) => [e.name, e]));
  const world = Number(env.WORLD_SIZE?.value);
  check(spec.completionMode === "Indexed", where, "the Job is Indexed (completion index = RANK)");
  check(world >= 2 && spec.parallelism === world && spec.completions === world, where,
        `parallelism ${spec.parallelism} = completions ${spec.completions} = WORLD_SIZE ${env.WORLD_SIZE?.value}`);
  check(env.RANK?.valueFrom?.fieldRef?.fieldPath === "metadata.annotations['batch.kubernetes.io/job-completion-index']" ||
        env.RANK?.value === "$(JOB_COMPLETION_INDEX)", where, "RANK is the Job completion index");
  const svc = objects.find((o) => o.kind === "Service" && o.metadata.name === pod.subdomain);
  check(svc?.spec.clusterIP === "None", where, `the pods' subdomain ${pod.subdomain} is a headless Service in the set`);
  check(svc && Object.entries(svc.spec.selector ?? {}).every(([k, v]) => spec.template.metadata.labels?.[k] === v), where,
        "the Service selects the Job's pods");
  check(env.MASTER_ADDR?.value === `${job.metadata.name}-0.${pod.subdomain}`, where,
        `MASTER_ADDR ${env.MASTER_ADDR?.value} is rank 0's pod, ${job.metadata.name}-0.${pod.subdomain}`);
  const port = Number(env.MASTER_PORT?.value);
  check(port > 0 && svc?.spec.ports.some((p) => p.port === port), where, `the Service carries MASTER_PORT ${port}`);
  check(pod.restartPolicy === "Never" && spec.backoffLimit === 0, where,
        "restartPolicy Never, backoffLimit 0 (a rank restarted alone could not rejoin its run)");
  const args = c.args ?? [];
  const value = (f) => args.find((x) => x.startsWith(`--${f}=`))?.slice(f.length + 3);
  check(value("repository") && value("model"), where, "rank 0 publishes the final checkpoint (--repository, --model)");
  for (const f of ["data", "out-dir", "repository"]) {
    const p = value(f);
    const m = c.volumeMounts.find((v) => within(p, v.mountPath));
    const vol = pod.volumes.find((v) => v.name === m?.name);
    check(m && !m.readOnly && vol?.persistentVolumeClaim, where, `--${f} ${p} is on a shared writable volume (${m?.mountPath})`);
  }
  const threads = Number(value("threads"));
  check(cpuCores(c.resources.requests.cpu) === threads, where, `requests.cpu ${c.resources.requests.cpu} = --threads ${threads}`);
  check(pod.securityContext.runAsNonRoot && c.securityContext.readOnlyRootFilesystem, where, "non-root, read-only root filesystem");
  check(/:[^/]+$/.test(c.image) && !c.image.endsWith(":latest"), where, `image ${c.image} has a pinned tag`);
}

function canonical(v) {
  if (Array.isArray(v)) return v.map(canonical);
  if (isPlainObject(v)) return Object.fromEntries(Object.keys(v).sort().map((k) => [k, canonical(v[k])]));
  return v;
}

async function checkKubernetes() {
  const k8s = path.join(deploy, "k8s");
  const dirs = [path.join(k8s, "base")];
  const overlays = path.join(k8s, "overlays");
  if (fs.existsSync(overlays)) for (const d of fs.readdirSync(overlays).sort()) dirs.push(path.join(overlays, d));
  const kustomize = argValue("--kustomize-cmd");
  for (const dir of dirs) {
    const name = rel(dir);
    let objects;
    try {
      objects = renderKustomization(dir);
    } catch (e) {
      fail(`k8s ${name}`, `render: ${e.message}`);
      continue;
    }
    pass(`k8s ${name}`, `rendered ${objects.length} objects`);
    const ids = objects.map(resId);
    check(new Set(ids).size === ids.length, `k8s ${name}`, "no two objects with the same kind, namespace and name");
    for (const o of objects) await validateK8sObject(o, `k8s ${name} ${o.kind}/${o.metadata?.name}`);
    checkK8sRules(objects, name);
    if (kustomize) {
      let theirs;
      try {
        theirs = YAML.parseAllDocuments(execSync(`${kustomize} ${JSON.stringify(dir)}`, { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] }))
          .map((d) => d.toJS()).filter(Boolean);
      } catch (e) {
        fail(`k8s ${name}`, `${kustomize}: ${String(e.stderr ?? e.message).trim()}`);
        continue;
      }
      const mine = new Map(objects.map((o) => [resId(o), JSON.stringify(canonical(o))]));
      const diff = [];
      for (const o of theirs) if (mine.get(resId(o)) !== JSON.stringify(canonical(o))) diff.push(resId(o));
      if (theirs.length !== objects.length) diff.push(`${theirs.length} objects vs ${objects.length}`);
      check(diff.length === 0, `k8s ${name}`, `same objects as \`${kustomize}\`${diff.length ? ": differ: " + diff.join(", ") : ""}`);
    }
  }
  // The distributed training Job (deploy/k8s/training): rendered,
  // validated, and its own rules.
  const training = path.join(k8s, "training");
  if (fs.existsSync(training)) {
    const name = rel(training);
    let objects;
    try {
      objects = renderKustomization(training);
      pass(`k8s ${name}`, `rendered ${objects.length} objects`);
      for (const o of objects) await validateK8sObject(o, `k8s ${name} ${o.kind}/${o.metadata?.name}`);
      checkTrainingRules(objects, name);
    } catch (e) {
      fail(`k8s ${name}`, `render: ${e.message}`);
    }
    if (kustomize && objects) {
      try {
        const theirs = YAML.parseAllDocuments(execSync(`${kustomize} ${JSON.stringify(training)}`, { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] }))
          .map((d) => d.toJS()).filter(Boolean);
        const mine = new Map(objects.map((o) => [resId(o), JSON.stringify(canonical(o))]));
        const diff = theirs.filter((o) => mine.get(resId(o)) !== JSON.stringify(canonical(o))).map(resId);
        check(diff.length === 0 && theirs.length === objects.length, `k8s ${name}`, `same objects as \`${kustomize}\`${diff.length ? ": differ: " + diff.join(", ") : ""}`);
      } catch (e) {
        fail(`k8s ${name}`, `${kustomize}: ${String(e.stderr ?? e.message).trim()}`);
      }
    }
  }
  // The gateway's nginx configuration is the shared template.
  const cm = readYamlDocs(configMapPath)[0];
  check(cm.data?.[configMapKey] === fs.readFileSync(templatePath, "utf8"), "k8s base",
        `${rel(configMapPath)} carries ${rel(templatePath)} byte for byte (else: node tests/deploy/validate.mjs --write-gateway-configmap)`);
}

// ---------------------------------------------------------------------------
// Compose.
function interpolate(text, env) {
  return text.replace(/\$\$|\$\{([A-Za-z_][A-Za-z0-9_]*)(?:(:?[-?])([^}]*))?\}/g, (all, name, op, arg) => {
    if (all === "$$") return "$";
    const v = env[name];
    if (op === ":-") return v ? v : arg;
    if (op === "-") return v !== undefined ? v : arg;
    if (op === ":?" || op === "?") {
      if (!v) throw new Error(`variable ${name} is required: ${arg}`);
      return v;
    }
    return v ?? "";
  });
}

function durationSeconds(s) {
  let total = 0;
  const re = /(\d+(?:\.\d+)?)(h|ms|m|s|us)/g;
  let m;
  while ((m = re.exec(s))) total += Number(m[1]) * { h: 3600, m: 60, s: 1, ms: 1e-3, us: 1e-6 }[m[2]];
  return total;
}

async function checkCompose() {
  const file = path.join(deploy, "compose/compose.yaml");
  const where = `compose ${rel(file)}`;
  const Ajv2019 = (await import(pathToFileURL(path.join(modules, "ajv/dist/2019.js")).href)).default;
  const addFormats = (await import(pathToFileURL(path.join(modules, "ajv-formats/dist/index.js")).href)).default;
  const schema = JSON.parse(fs.readFileSync(path.join(modules, "dclint/schemas/compose.schema.json"), "utf8"));
  // Draft-04 style "id" strings in the schema: ajv wants "$id" (dclint strips
  // them the same way).
  const stripIds = (v) => {
    if (isPlainObject(v)) {
      if (typeof v.id === "string") delete v.id;
      Object.values(v).forEach(stripIds);
    } else if (Array.isArray(v)) v.forEach(stripIds);
  };
  stripIds(schema);
  const ajv = new (Ajv2019.default ?? Ajv2019)({ allErrors: true, strict: false, allowUnionTypes: true });
  // The schema's one custom format: a port or range, with a protocol.
  ajv.addFormat("expose", /^\d+(-\d+)?(\/(tcp|udp|sctp))?$/);
  (addFormats.default ?? addFormats)(ajv);
  const validate = ajv.compile(schema);
  let doc;
  try {
    doc = YAML.parse(interpolate(fs.readFileSync(file, "utf8"), {}), { merge: true });
  } catch (e) {
    fail(where, e.message);
    return;
  }
  if (!validate(doc)) {
    fail(where, `compose-spec schema: ${ajv.errorsText(validate.errors, { separator: "; " })}`);
  } else pass(where, "valid against the compose-spec schema");
  const svc = doc.services ?? {};
  const mugl = svc.mugl;
  if (!check(mugl && svc.nginx && svc.prometheus && svc.grafana, where, "services mugl, nginx, prometheus, grafana")) return;
  const base = path.dirname(file);
  for (const [name, s] of Object.entries(svc)) {
    for (const v of s.volumes ?? []) {
      if (v.type !== "bind" || name === "mugl") continue;
      check(fs.existsSync(path.resolve(base, v.source)), where, `${name} mounts ${v.source}, which exists`);
    }
    if (s.build) {
      check(fs.existsSync(path.resolve(base, s.build.context, s.build.dockerfile)), where, `${name} builds ${s.build.dockerfile}`);
    }
  }
  const drain = Number(flagValue(mugl.command, "drain_timeout_s") ?? 30);
  check(durationSeconds(mugl.stop_grace_period) > drain, where, `stop_grace_period ${mugl.stop_grace_period} > --drain_timeout_s ${drain}`);
  check(mugl.stop_signal === "SIGTERM", where, "stop_signal SIGTERM (the server's drain)");
  check(flagValue(mugl.command, "admin_address")?.startsWith("127.0.0.1:"), where, "ModelAdmin on each container's loopback");
  check(!(mugl.ports ?? []).length, where, "replicas publish no port (only nginx does)");
  const repository = flagValue(mugl.command, "model_repository");
  if (repository !== undefined) {
    const mount = (mugl.volumes ?? []).find((v) => typeof v === "object" && within(repository, v.target));
    check(mount?.read_only === true, where, `the replicas' model repository ${repository} is a read-only mount`);
    check(Number(flagValue(mugl.command, "model_repository_poll_interval_s")) > 0, where,
          "--model_repository_poll_interval_s set explicitly");
    check(flagValue(mugl.command, "checkpoint") === undefined, where, "--model_repository without --checkpoint");
  }
  check(Number(mugl.deploy?.replicas) >= 2, where, `${mugl.deploy?.replicas} replicas`);
  check(/mugl-client health/.test(JSON.stringify(mugl.healthcheck?.test)), where, "health check through grpc.health.v1 (mugl-client health)");
  const nginxEnv = svc.nginx.environment;
  check(nginxEnv.MUGL_UPSTREAM_SERVERS?.includes(`mugl:${flagValue(mugl.command, "address").split(":").pop()}`), where, "nginx balances over the mugl service's gRPC port");
  const httpPort = flagValue(mugl.command, "http_address")?.split(":").pop();
  check(Number(httpPort) > 0 && nginxEnv.MUGL_HTTP_UPSTREAM_SERVERS?.includes(`mugl:${httpPort} `), where,
        `the replicas serve HTTP/JSON (--http_address, port ${httpPort}) and nginx balances over it`);
  const published = (svc.nginx.ports ?? []).map((p) => String(p).split(":").pop());
  check(published.includes(String(nginxEnv.MUGL_LISTEN)) && published.includes(String(nginxEnv.MUGL_HTTP_LISTEN)), where,
        `nginx publishes its gRPC (${nginxEnv.MUGL_LISTEN}) and HTTP (${nginxEnv.MUGL_HTTP_LISTEN}) ports`);
  check((svc.nginx.ports ?? []).every((p) => String(p).startsWith("127.0.0.1:")), where, "nginx publishes on the host's loopback only");
  const composeVars = Object.keys(nginxEnv).filter((n) => n.startsWith("MUGL_"));
  check(sameList(composeVars, templateVariables()), where,
        `nginx sets exactly the template variables (${templateVariables().join(", ")}; it sets ${composeVars.join(", ")})`);
  check(svc.nginx.volumes.some((v) => v.source.endsWith("nginx/mugl.conf.template") && v.target.startsWith("/etc/nginx/templates/")), where,
        "nginx renders deploy/nginx/mugl.conf.template");
  const prom = readYamlDocs(path.join(deploy, "prometheus/prometheus.yml"))[0];
  const job = prom.scrape_configs.find((j) => j.job_name === "mugl-server");
  const sd = job?.dns_sd_configs?.[0];
  check(sd?.names?.includes("mugl") && sd.port === Number(flagValue(mugl.command, "metrics_port")), where,
        "Prometheus finds every replica by DNS on the metrics port");

  // dclint's own rules (style and best practice), errors only.
  try {
    execSync(`node ${JSON.stringify(path.join(modules, "dclint/bin/dclint.cjs"))} --quiet --color=false ${JSON.stringify(file)}`,
             { encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
    pass(where, "dclint: no errors");
  } catch (e) {
    fail(where, `dclint: ${(e.stdout + e.stderr).trim()}`);
  }
}

// ---------------------------------------------------------------------------
// Dockerfile.
async function checkDockerfile() {
  const file = path.join(deploy, "docker/Dockerfile");
  const where = `docker ${rel(file)}`;
  const text = fs.readFileSync(file, "utf8");
  const utils = require(path.join(modules, "dockerfile-utils"));
  const problems = utils.validate(text);
  if (problems.length) {
    for (const p of problems) fail(where, `dockerfile-utils line ${p.range.start.line + 1}: ${p.message}`);
  } else pass(where, "dockerfile-utils lint: no problems");

  const { DockerfileParser } = require(path.join(modules, "dockerfile-ast"));
  const df = DockerfileParser.parse(text);
  const ins = df.getInstructions();
  const args = Object.fromEntries(df.getInitialARGs().map((i) => i.getArgumentsContent().split("=")));
  const froms = df.getFROMs();
  const images = froms.map((f) => f.getImageName()?.replace(/^\$\{(\w+)\}$/, (_, n) => args[n] ?? ""));
  check(froms.length >= 2, where, `multi-stage (${froms.length} stages)`);
  check(images.every((im) => /^debian:(12|bookworm)(-slim)?$/.test(im)), where, `Debian 12 bases: ${images.join(", ")}`);
  const last = ins.slice(ins.indexOf(froms[froms.length - 1]));
  const kw = (k) => last.filter((i) => i.getKeyword() === k);
  const user = kw("USER").pop()?.getArgumentsContent();
  check(user && !/^(root|0)(:|$)/.test(user), where, `runtime stage runs as ${user}`);
  check(kw("STOPSIGNAL").pop()?.getArgumentsContent() === "SIGTERM", where, "STOPSIGNAL SIGTERM");
  const hc = kw("HEALTHCHECK").pop()?.getRawArgumentsContent() ?? "";
  check(/mugl-client health/.test(hc), where, "HEALTHCHECK through grpc.health.v1 (mugl-client health)");
  const build = ins.slice(0, ins.indexOf(froms[1]));
  const runs = build.filter((i) => i.getKeyword() === "RUN").map((i) => i.getRawArgumentsContent()).join("\n");
  check(/scripts\/setup/.test(runs) && /scripts\/build/.test(runs), where, "build stage uses scripts/setup and scripts/build");
  const runtimeRuns = last.filter((i) => i.getKeyword() === "RUN").map((i) => i.getRawArgumentsContent()).join("\n");
  check(/--no-install-recommends/.test(runtimeRuns) && /rm -rf \/var\/lib\/apt\/lists/.test(runtimeRuns), where,
        "runtime packages without recommends, apt lists removed");
  check(!last.some((i) => i.getKeyword() === "COPY" && !i.getFlags().some((f) => f.getName() === "from")), where,
        "runtime stage copies only from the build stage");
  const entry = kw("ENTRYPOINT").pop()?.getRawArgumentsContent() ?? "";
  check(/^\[/.test(entry.trim()), where, "ENTRYPOINT in exec form (signals reach the server)");

  const ignore = fs.readFileSync(path.join(repo, ".dockerignore"), "utf8").split("\n").map((l) => l.trim()).filter((l) => l && !l.startsWith("#"));
  for (const must of [".git", "build", "build-*", "**/node_modules"]) check(ignore.includes(must), ".dockerignore", `excludes ${must}`);
  for (const need of ["CMakeLists.txt", "model", "server", "client", "proto", "tools", "scripts", "tests", "deploy"]) {
    check(!ignore.includes(need) && !ignore.includes(need + "/"), ".dockerignore", `keeps ${need}`);
  }
}

// ---------------------------------------------------------------------------
// Grafana dashboard and metric names.
function checkGrafana() {
  const file = path.join(deploy, "grafana/dashboards/mugl.json");
  const where = `grafana ${rel(file)}`;
  const dash = JSON.parse(fs.readFileSync(file, "utf8"));
  const metricsCc = fs.readFileSync(path.join(repo, "server/ops/metrics.cc"), "utf8");
  const defined = new Set();
  for (const m of metricsCc.matchAll(/Build(Counter|Gauge|Histogram)\(\)\s*\.Name\("([a-z_:]+)"\)/g)) {
    const [kind, name] = [m[1], m[2]];
    if (kind === "Histogram") for (const s of ["_bucket", "_sum", "_count"]) defined.add(name + s);
    else defined.add(name);
  }
  check(defined.size > 5, where, `server/ops/metrics.cc defines ${defined.size} series names`);
  const ds = readYamlDocs(path.join(deploy, "grafana/provisioning/datasources/prometheus.yaml"))[0].datasources[0];
  const ids = new Set();
  const titles = [];
  const used = new Set();
  for (const p of dash.panels) {
    check(!ids.has(p.id), where, `panel id ${p.id} unique`);
    ids.add(p.id);
    if (p.type === "row") continue;
    titles.push(p.title);
    check(p.datasource?.uid === ds.uid, where, `"${p.title}" uses the provisioned datasource ${ds.uid}`);
    check(p.gridPos.x + p.gridPos.w <= 24, where, `"${p.title}" fits the 24-column grid`);
    for (const t of p.targets) {
      for (const m of t.expr.matchAll(/\b(mugl_[a-z_]+)\b/g)) {
        used.add(m[1]);
        check(defined.has(m[1]), where, `"${p.title}" queries ${m[1]}, defined by server/ops/metrics.cc`);
      }
    }
  }
  for (const want of ["Motions/s", "latency", "Queue depth", "Batch size", "Errors", "Model version per replica"]) {
    check(titles.some((t) => t.toLowerCase().includes(want.toLowerCase())), where, `has a panel for ${want}`);
  }
  const provider = readYamlDocs(path.join(deploy, "grafana/provisioning/dashboards/mugl.yaml"))[0].providers[0];
  const compose = YAML.parse(interpolate(fs.readFileSync(path.join(deploy, "compose/compose.yaml"), "utf8"), {}), { merge: true });
  check(compose.services.grafana.volumes.some((v) => v.target === provider.options.path && v.source.endsWith("grafana/dashboards")), where,
        `the dashboard folder is mounted where the provider reads (${provider.options.path})`);
  const out = argValue("--dashboard-metrics");
  if (out) fs.writeFileSync(out, [...used].sort().join("\n") + "\n");
}

// --only k8s,compose,docker,grafana: some sections (the test's mutations).
const only = argValue("--only")?.split(",");
const run = (name) => !only || only.includes(name);
if (run("k8s")) await checkKubernetes();
if (run("compose")) await checkCompose();
if (run("docker")) await checkDockerfile();
if (run("grafana")) checkGrafana();
console.log(`validate.mjs: ${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
