#!/usr/bin/env node
// End-to-end check of orthonetd from a client that has never seen our .proto file: like grpcurl,
// it learns the whole API through gRPC server reflection (grpc.reflection.v1alpha) and then calls
// it. If the daemon's reflection, health service or wire behaviour drifts, this fails.
//
// Usage: node reflection_client.js HOST:PORT PCD_FILE_A PCD_FILE_B
// Exit status 0 when every step passed; 1 with a "FAIL ..." line otherwise; 2 on bad usage.
'use strict';

const fs = require('fs');
const grpc = require('@grpc/grpc-js');
const { GrpcReflection } = require('grpc-js-reflection-client');

const DEADLINE_MS = 10000;
const RECOGNIZER = 'orthonet.v1.Recognizer';
const HEALTH = 'grpc.health.v1.Health';

// Every call gets its own deadline so a wedged daemon fails the test instead of hanging it.
const callOptions = () => ({ deadline: Date.now() + DEADLINE_MS });

function fail(msg) {
  throw new Error(msg);
}

function ok(step, msg) {
  console.log(`ok   ${step}: ${msg}`);
}

// Promisified unary call on a grpc-js client built from the reflected package.
function unary(client, method, request) {
  return new Promise((resolve, reject) => {
    client[method](request, new grpc.Metadata(), callOptions(), (err, res) => (err ? reject(err) : resolve(res)));
  });
}

// Types built from reflected descriptors keep the proto field names (view_id, request_id), while
// types loaded from .proto text by protobufjs default to camelCase (viewId, requestId). A wrong
// key is silently dropped by the serializer, so map every key we send onto a field that the
// loaded type really has, and fail loudly if there is none.
const toCamel = (s) => s.replace(/_([a-z0-9])/g, (_, c) => c.toUpperCase());
const toSnake = (s) => s.replace(/[A-Z]/g, (c) => '_' + c.toLowerCase());

function shape(type, obj) {
  const out = {};
  for (const [key, value] of Object.entries(obj)) {
    const field = type.fields[key] || type.fields[toCamel(key)] || type.fields[toSnake(key)];
    if (!field) fail(`reflected type ${type.fullName} has no field "${key}" (has: ${Object.keys(type.fields).join(', ')})`);
    const sub = field.resolve().resolvedType;
    const isMessage = sub && sub.fields !== undefined; // enums have no fields
    out[field.name] = !isMessage ? value : field.repeated ? value.map((v) => shape(sub, v)) : shape(sub, value);
  }
  return out;
}

// Reads a response field under either naming.
function get(obj, name) {
  if (obj == null) return undefined;
  return obj[name] !== undefined ? obj[name] : obj[toCamel(name)];
}

// Fetches a service's descriptors by symbol (not by file name, which a foreign client cannot
// know) and returns a grpc-js client for it plus the protobufjs Root that describes its types.
async function reflectedClient(reflection, address, serviceName) {
  const descriptor = await reflection.getDescriptorBySymbol(serviceName, new grpc.Metadata(), callOptions());
  // longs as strings: uint64 view ids must not lose precision; enums as their names (SERVING).
  const pkg = descriptor.getPackageObject({ longs: String, enums: String, defaults: true });
  const Ctor = serviceName.split('.').reduce((o, part) => (o ? o[part] : undefined), pkg);
  if (typeof Ctor !== 'function') fail(`reflection gave no client constructor for ${serviceName}`);
  return { client: new Ctor(address, grpc.credentials.createInsecure()), root: descriptor.getProtobufJsRoot() };
}

async function main(address, pcdA, pcdB) {
  const bytesA = fs.readFileSync(pcdA);
  const bytesB = fs.readFileSync(pcdB);

  // 1. The daemon must announce both services through reflection.
  const reflection = new GrpcReflection(address, grpc.credentials.createInsecure());
  // waitForReady: a daemon that was just started may not be listening yet; give it the deadline.
  const firstCall = new grpc.Metadata({ waitForReady: true });
  const services = await reflection.listServices('*', firstCall, callOptions());
  for (const s of [RECOGNIZER, HEALTH]) {
    if (!services.includes(s)) fail(`reflection does not list ${s} (listed: ${services.join(', ')})`);
  }
  ok('list-services', services.join(', '));

  // 2. Standard health check of the whole server (service "").
  const health = await reflectedClient(reflection, address, HEALTH);
  const hReq = shape(health.root.lookupType('grpc.health.v1.HealthCheckRequest'), { service: '' });
  const hRes = await unary(health.client, 'Check', hReq);
  const status = get(hRes, 'status');
  if (status !== 'SERVING' && status !== 1) fail(`Health/Check status is ${status}, want SERVING`);
  ok('health-check', `status ${status}`);

  const rec = await reflectedClient(reflection, address, RECOGNIZER);
  const T = (name) => rec.root.lookupType(`orthonet.v1.${name}`);

  // 3. Teach one view of each object, sent as whole PCD files (bytes field).
  const teach = async (category, bytes, requestId) => {
    const req = shape(T('TeachRequest'), { category, views: [{ pcd: bytes }], request_id: requestId });
    const res = await unary(rec.client, 'Teach', req);
    if (get(res, 'category') !== category) fail(`Teach ${category} answered category "${get(res, 'category')}"`);
    // A replayed request_id returns the first answer, so this holds for retries too.
    const stored = Number(get(res, 'stored_views'));
    if (stored !== 1) fail(`Teach ${category} stored ${stored} views, want 1`);
    ok('teach', `${category}: created=${get(res, 'created')} stored_views=${stored} ` +
      `category_views=${get(res, 'category_views')} view_ids=[${(get(res, 'view_ids') || []).join(',')}]`);
  };
  await teach('node_mug', bytesA, 'node-teach-1');
  await teach('node_box', bytesB, 'node-teach-2');

  // 4. The exact taught cloud must come back as its category, with a handle for Correct.
  const rReq = shape(T('RecognizeRequest'), { cloud: { pcd: bytesA }, top_k: 2 });
  const rRes = await unary(rec.client, 'Recognize', rReq);
  const got = { category: get(rRes, 'category'), known: get(rRes, 'known'), viewId: get(rRes, 'view_id') };
  if (got.category !== 'node_mug' || got.known !== true || !got.viewId) {
    fail(`Recognize ${pcdA}: got category="${got.category}" known=${got.known} view_id="${got.viewId}", ` +
      'want node_mug, true, non-empty');
  }
  ok('recognize', `category=${got.category} known=${got.known} distance=${get(rRes, 'distance')} ` +
    `confidence=${get(rRes, 'confidence')} view_id=${got.viewId}`);

  // 5. Both categories must be listed.
  const lRes = await unary(rec.client, 'ListCategories', shape(T('ListCategoriesRequest'), {}));
  const listed = (get(lRes, 'categories') || []).map((c) => `${get(c, 'name')}(${get(c, 'views')})`);
  for (const name of ['node_mug', 'node_box']) {
    if (!listed.some((s) => s.startsWith(name + '('))) fail(`ListCategories lacks ${name} (got: ${listed.join(', ')})`);
  }
  ok('list-categories', listed.join(', '));

  // 6. An empty cloud is the client's mistake: INVALID_ARGUMENT with a message saying what to fix.
  try {
    await unary(rec.client, 'Recognize', shape(T('RecognizeRequest'), { cloud: { xyz: [] } }));
    fail('Recognize with an empty cloud succeeded, want INVALID_ARGUMENT');
  } catch (err) {
    if (err.code === undefined) throw err; // our own fail() above, not a gRPC status
    if (err.code !== grpc.status.INVALID_ARGUMENT) {
      fail(`Recognize with an empty cloud gave ${grpc.status[err.code]} (${err.code}): ${err.details}, want INVALID_ARGUMENT`);
    }
    if (!err.details) fail('Recognize with an empty cloud gave INVALID_ARGUMENT without a message');
    ok('recognize-empty', `INVALID_ARGUMENT: ${err.details}`);
  }

  health.client.close();
  rec.client.close();
}

const args = process.argv.slice(2);
if (args.length !== 3) {
  console.error('usage: node reflection_client.js HOST:PORT PCD_FILE_A PCD_FILE_B');
  process.exit(2);
}
main(...args).then(
  () => {
    console.log('PASS reflection client: all steps passed');
    // The reflection library keeps its own channel open; exit instead of waiting for it.
    process.exit(0);
  },
  (err) => {
    console.error(`FAIL reflection client: ${err && err.message ? err.message : err}`);
    process.exit(1);
  },
);
