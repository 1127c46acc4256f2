#!/usr/bin/env node
// A stand-in for grpcurl (https://github.com/fullstorydev/grpcurl), which is not packaged for
// Debian 12, so that the grpcurl command lines shown in README.md can be run verbatim in CI
// (see readme_examples.sh). It is built on @grpc/grpc-js and the third-party
// grpc-js-reflection-client: like grpcurl without -proto/-protoset, it learns every service, method
// and message only through gRPC server reflection (grpc.reflection.v1, falling back to v1alpha)
// and never reads a .proto file.
//
// It implements only this subset of grpcurl's command line, with grpcurl's semantics:
//   grpcurl -plaintext [FLAGS] ADDRESS list [SERVICE]
//   grpcurl -plaintext [FLAGS] ADDRESS describe [SYMBOL]
//   grpcurl -plaintext [FLAGS] [-d JSON | -d @] ADDRESS pkg.Service/Method     (unary methods only)
// FLAGS: -d DATA, -H 'name: value' (repeatable), -max-time SECONDS (default here: 10, grpcurl has
// none), -connect-timeout SECONDS (default 10), -emit-defaults, -allow-unknown-fields,
// -format json. Anything else (TLS, -proto/-protoset, -v, streaming methods, the JSON forms of
// well-known types such as Timestamp or Any) is refused with a message rather than guessed at.
//
// Output follows grpcurl, which prints through jsonpb + json.Indent and, for the messages it builds
// from reflection, the JSON code of github.com/jhump/protoreflect/dynamic: proto3 JSON mapping with
// lowerCamelCase names (or proto names: ORTHONET_GRPCURL_JSON_NAMES below), fields in field-number
// order, 2-space indentation, unset fields left out unless -emit-defaults, 64-bit integers as
// strings, bytes as base64, enums as names, floats as Go's %g (shortest digits; 1e-05,
// 1.2345679e+08). Request JSON takes lowerCamelCase or proto names, bytes as base64, numbers
// quoted or not. A non-OK status prints
//   ERROR:
//     Code: InvalidArgument
//     Message: ...
// on stderr and exits with 64 + the status code; other failures exit 1, usage errors exit 2.
// Field names in answers: grpcurl v1.8.5 prints a field under the json_name its descriptor carries,
// else under its proto name (protoreflect dynamic's marshalKnownFieldJSON). The descriptors that
// orthonetd's reflection serves carry no json_name, so a real grpcurl prints "view_id" against
// orthonetd, where other proto3 JSON printers write "viewId"; both are valid proto3 JSON. The
// environment variable ORTHONET_GRPCURL_JSON_NAMES picks which one this stand-in prints:
//   camel (the default, also when unset or empty): lowerCamelCase ("viewId", "storedViews");
//   proto: as grpcurl does, the descriptor's json_name if any, else the proto name ("view_id").
// Any other value is a usage error (exit 2). Requests take either spelling in both settings.
// `describe` prints protoprint-like text (sorted elements, fully-qualified type names), similar to
// but not byte-identical with grpcurl's; comments are not shown (servers built with protoc's C++
// generator do not ship them).
'use strict';

const path = require('path');
const grpc = require('@grpc/grpc-js');
const { GrpcReflection } = require('grpc-js-reflection-client');
const protobuf = require('protobufjs');
const Long = require('long');

const PROG = 'grpcurl';

// ---------------------------------------------------------------------------------------------
// Exits and messages (mirroring grpcurl's fail(): usage errors exit 2, other errors exit 1).

class Exit extends Error {
  constructor(code, text) {
    super(text || `exit ${code}`);
    this.exitCode = code;
    this.text = text;
  }
}
const usageError = (msg) => new Exit(2, `${msg}\nTry '${PROG} -help' for more details.`);
const failure = (msg) => new Exit(1, msg);

// grpc-js status numbers to the names Go's codes.Code.String() prints.
const CODE_NAMES = ['OK', 'Canceled', 'Unknown', 'InvalidArgument', 'DeadlineExceeded', 'NotFound',
  'AlreadyExists', 'PermissionDenied', 'ResourceExhausted', 'FailedPrecondition', 'Aborted',
  'OutOfRange', 'Unimplemented', 'Internal', 'Unavailable', 'DataLoss', 'Unauthenticated'];
const codeName = (c) => CODE_NAMES[c] || `Code(${c})`;
// Go's status error text: "rpc error: code = X desc = Y".
const rpcErrorText = (err) => (err && err.code !== undefined
  ? `rpc error: code = ${codeName(err.code)} desc = ${err.details}` : String(err && err.message ? err.message : err));

// ---------------------------------------------------------------------------------------------
// Command line (Go flag package rules: -flag or --flag, -flag=value or -flag value, flags end at
// the first non-flag argument or at "--").

const USAGE = `Usage (grpcurl stand-in, see the header of ${path.basename(__filename)}):
  ${PROG} -plaintext [flags] ADDRESS list [SERVICE]
  ${PROG} -plaintext [flags] ADDRESS describe [SYMBOL]
  ${PROG} -plaintext [flags] [-d DATA] ADDRESS SERVICE/METHOD
Flags:
  -plaintext               use plain-text HTTP/2 (required: TLS is not supported here)
  -d DATA                  JSON request data; '@' reads it from stdin; none means an empty request
  -H 'name: value'         extra metadata header (repeatable)
  -max-time SECONDS        deadline for the whole operation (default 10)
  -connect-timeout SECONDS how long to wait for the connection (default 10)
  -emit-defaults           print fields that have default values
  -allow-unknown-fields    ignore unknown fields in the request JSON
  -format json             the only format supported
  -help                    this text`;

const BOOL_FLAGS = new Set(['plaintext', 'emit-defaults', 'allow-unknown-fields', 'help', 'h']);
const VALUE_FLAGS = new Set(['d', 'H', 'max-time', 'connect-timeout', 'format']);
const UNSUPPORTED = new Set(['insecure', 'cacert', 'cert', 'key', 'servername', 'authority', 'proto',
  'protoset', 'import-path', 'v', 'vv', 'veryverbose', 'msg-template', 'unix', 'rpc-header',
  'reflect-header', 'expand-headers', 'format-error', 'keepalive-time', 'max-msg-sz', 'user-agent',
  'alts', 'use-reflection', 'protoset-out', 'proto-out-dir']);

function parseSeconds(name, v) {
  const n = Number(v);
  if (v === '' || !Number.isFinite(n)) throw usageError(`invalid value "${v}" for flag -${name}: parse error`);
  return n;
}

function parseArgs(argv) {
  const o = { plaintext: false, data: undefined, headers: [], maxTime: 10, connectTimeout: 10,
    emitDefaults: false, allowUnknown: false, format: 'json' };
  let i = 0;
  for (; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--') { i++; break; }
    if (a.length < 2 || a[0] !== '-') break;
    let name = a.slice(a[1] === '-' ? 2 : 1);
    let value;
    const eq = name.indexOf('=');
    if (eq >= 0) { value = name.slice(eq + 1); name = name.slice(0, eq); }
    if (UNSUPPORTED.has(name)) throw usageError(`flag -${name} is not supported by this grpcurl stand-in`);
    if (BOOL_FLAGS.has(name)) {
      let on = true;
      if (value !== undefined) {
        if (/^(1|t|T|true|TRUE|True)$/.test(value)) on = true;
        else if (/^(0|f|F|false|FALSE|False)$/.test(value)) on = false;
        else throw usageError(`invalid boolean value "${value}" for -${name}: parse error`);
      }
      if (name === 'help' || name === 'h') throw new Exit(0, USAGE);
      if (name === 'plaintext') o.plaintext = on;
      if (name === 'emit-defaults') o.emitDefaults = on;
      if (name === 'allow-unknown-fields') o.allowUnknown = on;
      continue;
    }
    if (!VALUE_FLAGS.has(name)) throw usageError(`flag provided but not defined: -${name}`);
    if (value === undefined) {
      if (i + 1 >= argv.length) throw usageError(`flag needs an argument: -${name}`);
      value = argv[++i];
    }
    if (name === 'd') o.data = value;
    else if (name === 'H') o.headers.push(value);
    else if (name === 'max-time') o.maxTime = parseSeconds(name, value);
    else if (name === 'connect-timeout') o.connectTimeout = parseSeconds(name, value);
    else if (name === 'format') {
      if (value !== 'json') throw usageError(`-format ${value} is not supported by this grpcurl stand-in (only json)`);
    }
  }
  let args = argv.slice(i);
  if (args.length === 0) throw usageError('Too few arguments.');
  if (args[0] !== 'list' && args[0] !== 'describe') { o.target = args[0]; args = args.slice(1); }
  if (args.length === 0) throw usageError('Too few arguments.');
  if (args[0] === 'list' || args[0] === 'describe') { o.verb = args[0]; args = args.slice(1); } else o.verb = 'invoke';
  if (o.verb === 'invoke') { o.symbol = args[0]; args = args.slice(1); }
  else {
    if (o.data !== undefined && o.data !== '') process.stderr.write(`Warning: The -d argument is not used with '${o.verb}' verb.\n`);
    if (args.length > 0) { o.symbol = args[0]; args = args.slice(1); }
  }
  if (args.length > 0) throw usageError('Too many arguments.');
  if (!o.target) throw usageError('No host:port specified.');
  if (!o.plaintext) throw usageError('this grpcurl stand-in supports only -plaintext (no TLS)');
  if (o.maxTime <= 0) o.maxTime = 10;
  o.jsonNames = jsonNamesSetting(process.env.ORTHONET_GRPCURL_JSON_NAMES);
  return o;
}

// ORTHONET_GRPCURL_JSON_NAMES (see the header): 'camel' or 'proto'.
function jsonNamesSetting(value) {
  if (value === undefined || value === '') return 'camel';
  if (value !== 'camel' && value !== 'proto') {
    throw usageError(`ORTHONET_GRPCURL_JSON_NAMES=${value}: expected camel or proto`);
  }
  return value;
}

// ---------------------------------------------------------------------------------------------
// Descriptors, fetched through the reflection client and indexed by fully-qualified name.

class Registry {
  constructor() {
    this.files = new Map(); // name -> FileDescriptorProto (decoded by protobufjs/ext/descriptor)
    this.symbols = new Map(); // full name (no leading dot) -> { kind, desc, parent, file }
  }

  addFile(fd) {
    if (this.files.has(fd.name)) return;
    this.files.set(fd.name, fd);
    const pkg = fd['package'] || '';
    const q = (name, scope) => (scope ? `${scope}.${name}` : name);
    const addMessage = (m, scope) => {
      const full = q(m.name, scope);
      const info = { kind: 'message', desc: m, full, file: fd, fields: [], byNumber: new Map(), byName: new Map() };
      this.symbols.set(full, info);
      for (const f of m.field || []) {
        const fi = { kind: 'field', desc: f, full: `${full}.${f.name}`, parent: info, file: fd,
          jsonName: f.jsonName || jsonCamelCase(f.name) };
        info.fields.push(fi);
        info.byNumber.set(f.number, fi);
        info.byName.set(f.name, fi);
        this.symbols.set(fi.full, fi);
      }
      for (const n of m.nestedType || []) addMessage(n, full);
      for (const e of m.enumType || []) addEnum(e, full);
    };
    const addEnum = (e, scope) => {
      const full = q(e.name, scope);
      const info = { kind: 'enum', desc: e, full, file: fd, byNumber: new Map(), byName: new Map() };
      for (const v of e.value || []) {
        if (!info.byNumber.has(v.number)) info.byNumber.set(v.number, v.name);
        info.byName.set(v.name, v.number);
        // Enum values are scoped like their enum's siblings (C++ scoping rules).
        this.symbols.set(q(v.name, scope), { kind: 'enum value', desc: v, full: q(v.name, scope), parent: info, file: fd });
      }
      this.symbols.set(full, info);
    };
    for (const m of fd.messageType || []) addMessage(m, pkg);
    for (const e of fd.enumType || []) addEnum(e, pkg);
    for (const s of fd.service || []) {
      const full = q(s.name, pkg);
      const info = { kind: 'service', desc: s, full, file: fd, methods: new Map() };
      this.symbols.set(full, info);
      for (const mt of s.method || []) {
        const mi = { kind: 'method', desc: mt, full: `${full}.${mt.name}`, parent: info, file: fd };
        info.methods.set(mt.name, mi);
        this.symbols.set(mi.full, mi);
      }
    }
  }

  get(full) {
    return this.symbols.get(full.replace(/^\./, ''));
  }

  // The message (or enum) a field refers to.
  typeOf(field) {
    const t = this.get(field.desc.typeName || '');
    if (!t) throw failure(`cannot resolve type ${field.desc.typeName} of field ${field.full}`);
    return t;
  }
}

// protoc's default JSON name: drop underscores, upper-case the lower-case letter after each.
function jsonCamelCase(name) {
  let out = '';
  let upper = false;
  for (const c of name) {
    if (c === '_') { upper = true; continue; }
    out += upper && c >= 'a' && c <= 'z' ? c.toUpperCase() : c;
    upper = false;
  }
  return out;
}

// Talks to the server: one channel shared by reflection and calls.
class Session {
  constructor(opts) {
    this.opts = opts;
    this.deadline = Date.now() + opts.maxTime * 1000;
    this.channel = new grpc.Channel(opts.target, grpc.credentials.createInsecure(), {});
    this.metadata = new grpc.Metadata();
    for (const h of opts.headers) {
      const colon = h.indexOf(':');
      const key = (colon < 0 ? h : h.slice(0, colon)).trim().toLowerCase();
      const value = colon < 0 ? '' : h.slice(colon + 1).trim();
      try {
        this.metadata.add(key, key.endsWith('-bin') ? Buffer.from(value, 'base64') : value);
      } catch (err) {
        throw usageError(`invalid header "${h}": ${err.message}`);
      }
    }
    this.registry = new Registry();
    this.reflection = null;
  }

  callOptions() {
    return { deadline: this.deadline };
  }

  close() {
    this.channel.close();
  }

  // grpcurl blocks until the connection is up (-connect-timeout) before doing anything else.
  async dial() {
    const client = new grpc.Client(this.opts.target, grpc.credentials.createInsecure(), { channelOverride: this.channel });
    const deadline = Math.min(this.deadline, Date.now() + this.opts.connectTimeout * 1000);
    await new Promise((resolve, reject) => client.waitForReady(deadline, (err) => (err ? reject(err) : resolve())))
      .catch((err) => {
        throw failure(`Failed to dial target host "${this.opts.target}": ${/deadline/i.test(err.message)
          ? 'context deadline exceeded' : err.message}`);
      });
  }

  // Like grpcurl's reflection client: try grpc.reflection.v1 first, fall back to v1alpha when the
  // server does not implement v1.
  async reflect(fn) {
    if (this.reflection) return fn(this.reflection);
    const make = (version) => new GrpcReflection(this.opts.target, grpc.credentials.createInsecure(),
      { channelOverride: this.channel }, version);
    try {
      const r = make('v1');
      const res = await fn(r);
      this.reflection = r;
      return res;
    } catch (err) {
      if (!/\b12 UNIMPLEMENTED\b/.test(String(err && err.message))) throw err;
    }
    this.reflection = make('v1alpha');
    return fn(this.reflection);
  }

  async listServices() {
    return this.reflect((r) => r.listServices('*', this.metadata.clone(), this.callOptions()));
  }

  // Loads the file that defines `symbol` and everything it imports; false when the server does
  // not know the symbol.
  async loadSymbol(symbol) {
    if (this.registry.get(symbol)) return true;
    let files;
    try {
      files = await this.reflect(async (r) => {
        const bytes = await r.getProtoDescriptorBySymbol(symbol, this.metadata.clone(), this.callOptions());
        return r.resolveDescriptorRecursive(bytes, this.metadata.clone(), this.callOptions());
      });
    } catch (err) {
      const msg = String(err && err.message);
      if (/not found|NOT_FOUND/i.test(msg)) return false;
      throw err;
    }
    for (const fd of files.values()) this.registry.addFile(fd);
    return !!this.registry.get(symbol);
  }

  // Finds a symbol; like grpcurl, "pkg.Svc.Method" and "pkg.Msg.field" are found through their
  // parent when the server does not index them by themselves.
  async findSymbol(symbol) {
    symbol = symbol.replace(/^\./, '');
    if (await this.loadSymbol(symbol)) return this.registry.get(symbol);
    const dot = symbol.lastIndexOf('.');
    if (dot > 0 && (await this.loadSymbol(symbol.slice(0, dot)))) return this.registry.get(symbol) || null;
    return null;
  }

  unary(methodPath, request) {
    const client = new grpc.Client(this.opts.target, grpc.credentials.createInsecure(), { channelOverride: this.channel });
    return new Promise((resolve, reject) => {
      client.makeUnaryRequest(methodPath, (b) => b, (b) => b, request, this.metadata.clone(), this.callOptions(),
        (err, res) => (err ? reject(err) : resolve(res)));
    });
  }
}

// ---------------------------------------------------------------------------------------------
// A small JSON reader that keeps numbers as text (so 64-bit integers keep every digit) and reads
// a stream of concatenated values, as grpcurl does with -d.

function parseJsonStream(text) {
  let i = 0;
  const values = [];
  const err = (msg) => new Error(`invalid JSON at offset ${i}: ${msg}`);
  const ws = () => { while (i < text.length && ' \t\r\n'.includes(text[i])) i++; };
  const value = () => {
    ws();
    const c = text[i];
    if (c === '{') {
      i++;
      const entries = [];
      ws();
      if (text[i] === '}') { i++; return { t: 'obj', entries }; }
      for (;;) {
        ws();
        if (text[i] !== '"') throw err('expected a string key');
        const k = str();
        ws();
        if (text[i] !== ':') throw err('expected ":"');
        i++;
        entries.push([k, value()]);
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === '}') { i++; return { t: 'obj', entries }; }
        throw err('expected "," or "}"');
      }
    }
    if (c === '[') {
      i++;
      const items = [];
      ws();
      if (text[i] === ']') { i++; return { t: 'arr', items }; }
      for (;;) {
        items.push(value());
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === ']') { i++; return { t: 'arr', items }; }
        throw err('expected "," or "]"');
      }
    }
    if (c === '"') return { t: 'str', v: str() };
    for (const [word, node] of [['true', { t: 'bool', v: true }], ['false', { t: 'bool', v: false }], ['null', { t: 'null' }]]) {
      if (text.startsWith(word, i)) { i += word.length; return node; }
    }
    const m = /^-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?/.exec(text.slice(i, i + 400));
    if (m && m[0]) { i += m[0].length; return { t: 'num', raw: m[0] }; }
    throw err(c === undefined ? 'unexpected end of input' : `unexpected character ${JSON.stringify(c)}`);
  };
  const str = () => {
    const start = i;
    i++;
    while (i < text.length && text[i] !== '"') {
      if (text[i] === '\\') i++;
      else if (text.charCodeAt(i) < 0x20) throw err('control character in string');
      i++;
    }
    if (i >= text.length) throw err('unterminated string');
    i++;
    return JSON.parse(text.slice(start, i));
  };
  for (;;) {
    ws();
    if (i >= text.length) return values;
    values.push(value());
  }
}

// ---------------------------------------------------------------------------------------------
// The JSON mapping. grpcurl reads and prints JSON through jsonpb, which hands its dynamic messages
// (github.com/jhump/protoreflect/dynamic) their own JSON code; the rules below are that code's:
// requests may name fields by JSON or proto name, scalars may be quoted, a repeated field may be
// given one bare value; answers list fields in field-number order, print floats like Go's
// strconv.FormatFloat(f, 'g', -1, bits) (so 9.2e-05), quote 64-bit integers and leave unset
// fields out unless -emit-defaults.

const T = { DOUBLE: 1, FLOAT: 2, INT64: 3, UINT64: 4, INT32: 5, FIXED64: 6, FIXED32: 7, BOOL: 8,
  STRING: 9, GROUP: 10, MESSAGE: 11, BYTES: 12, UINT32: 13, ENUM: 14, SFIXED32: 15, SFIXED64: 16,
  SINT32: 17, SINT64: 18 };
const typeNum = (f) => (typeof f.desc.type === 'number' ? f.desc.type : T[String(f.desc.type).replace(/^TYPE_/, '')]);
const isRepeated = (f) => f.desc.label === 3 || f.desc.label === 'LABEL_REPEATED';
const WIRE = (t) => ({ [T.DOUBLE]: 1, [T.FIXED64]: 1, [T.SFIXED64]: 1, [T.FLOAT]: 5, [T.FIXED32]: 5, [T.SFIXED32]: 5,
  [T.STRING]: 2, [T.BYTES]: 2, [T.MESSAGE]: 2, [T.GROUP]: 3 }[t] || 0);
const WRITE = { [T.DOUBLE]: 'double', [T.FLOAT]: 'float', [T.INT64]: 'int64', [T.UINT64]: 'uint64', [T.INT32]: 'int32',
  [T.FIXED64]: 'fixed64', [T.FIXED32]: 'fixed32', [T.BOOL]: 'bool', [T.STRING]: 'string', [T.BYTES]: 'bytes',
  [T.UINT32]: 'uint32', [T.ENUM]: 'int32', [T.SFIXED32]: 'sfixed32', [T.SFIXED64]: 'sfixed64', [T.SINT32]: 'sint32',
  [T.SINT64]: 'sint64' };
const INT32_RANGE = [-(2n ** 31n), 2n ** 31n - 1n];
const INT64_RANGE = [-(2n ** 63n), 2n ** 63n - 1n];
const UINT32_MAX = 2n ** 32n - 1n;
const UINT64_MAX = 2n ** 64n - 1n;
const SIGNED = new Set([T.INT32, T.SINT32, T.SFIXED32, T.INT64, T.SINT64, T.SFIXED64]);
const UNSIGNED_64 = new Set([T.UINT64, T.FIXED64]);
const IS_64 = new Set([T.INT64, T.UINT64, T.FIXED64, T.SFIXED64, T.SINT64]);

// Well-known types have their own JSON forms, which this stand-in does not implement.
const SPECIAL_WKT = /^google\.protobuf\.(Any|Timestamp|Duration|Struct|Value|ListValue|FieldMask|(Double|Float|Int64|UInt64|Int32|UInt32|Bool|String|Bytes)Value)$/;
function checkWkt(msg) {
  if (SPECIAL_WKT.test(msg.full)) throw failure(`the JSON form of ${msg.full} is not supported by this grpcurl stand-in`);
}

// Decoded descriptors keep unset fields on the prototype, so "is set" is an own-property test.
const has = (o, k) => Object.prototype.hasOwnProperty.call(o, k);
const oneofOf = (f) => (has(f.desc, 'oneofIndex') ? f.desc.oneofIndex : undefined);
const isMapField = (reg, f) => isRepeated(f) && typeNum(f) === T.MESSAGE &&
  !!(reg.typeOf(f).desc.options && reg.typeOf(f).desc.options.mapEntry);
const byNumber = (a, b) => a.desc.number - b.desc.number;

function describeNode(n) {
  return n.t === 'num' ? n.raw : n.t === 'str' ? JSON.stringify(n.v) : n.t === 'bool' ? String(n.v) : n.t === 'null' ? 'null' : n.t === 'obj' ? 'object' : 'array';
}

// A number token or a string (dynamic messages read both, via json.Number).
function numberText(f, node) {
  if (node.t === 'null') return '0';
  if (node.t === 'num') return node.raw;
  if (node.t === 'str') return node.v;
  throw new Error(`bad input: expecting number ; instead got ${describeNode(node)} (field ${f.desc.name})`);
}

// strconv.ParseInt / ParseUint (base 10) plus the range of the field's type.
function parseInteger(f, node, t) {
  const s = numberText(f, node);
  const signed = SIGNED.has(t);
  if (!(signed ? /^[+-]?[0-9]+$/ : /^[0-9]+$/).test(s)) {
    throw new Error(`strconv.Parse${signed ? 'Int' : 'Uint'}: parsing ${JSON.stringify(s)}: invalid syntax (field ${f.desc.name})`);
  }
  const v = BigInt(s);
  const [lo, hi] = signed ? (IS_64.has(t) ? INT64_RANGE : INT32_RANGE) : [0n, IS_64.has(t) ? UINT64_MAX : UINT32_MAX];
  if (v < lo || v > hi) throw new Error(`numeric value is out of range (field ${f.desc.name}: ${s})`);
  return IS_64.has(t) ? Long.fromString(v.toString(), UNSIGNED_64.has(t)) : Number(v);
}

// strconv.ParseFloat(s, 64); a float field then takes float32(f), which may round to infinity.
function parseFloatValue(f, node) {
  const s = numberText(f, node);
  if (/^[+-]?(inf|infinity)$/i.test(s)) return s[0] === '-' ? -Infinity : Infinity;
  if (/^nan$/i.test(s)) return NaN;
  if (!/^[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?$/.test(s)) {
    throw new Error(`strconv.ParseFloat: parsing ${JSON.stringify(s)}: invalid syntax (field ${f.desc.name})`);
  }
  const v = Number(s);
  if (!Number.isFinite(v)) throw new Error(`strconv.ParseFloat: parsing ${JSON.stringify(s)}: value out of range (field ${f.desc.name})`);
  return v;
}

// base64.StdEncoding.DecodeString: the standard alphabet, padded; CR and LF are ignored.
function decodeBase64(f, s) {
  const clean = s.replace(/[\r\n]/g, '');
  if (clean.length % 4 !== 0 || !/^[A-Za-z0-9+/]*={0,2}$/.test(clean)) {
    throw new Error(`illegal base64 data in field ${f.desc.name}`);
  }
  return Buffer.from(clean, 'base64');
}

function defaultValue(t) {
  switch (t) {
    case T.STRING: return '';
    case T.BYTES: return Buffer.alloc(0);
    case T.BOOL: return false;
    default: return IS_64.has(t) ? Long.fromInt(0, UNSIGNED_64.has(t)) : 0;
  }
}

// One JSON value of field f (an element, for repeated fields) as the value the protobufjs Writer
// method takes, or, for messages, the encoded bytes. null reads as the zero value.
function elementFromJson(reg, f, node, opts) {
  const t = typeNum(f);
  switch (t) {
    case T.MESSAGE: return messageFromJson(reg, reg.typeOf(f), node, opts);
    case T.GROUP: throw new Error(`groups (field ${f.full}) are not supported by this grpcurl stand-in`);
    case T.DOUBLE: case T.FLOAT: return parseFloatValue(f, node);
    case T.BOOL:
      if (node.t === 'null') return false;
      if (node.t === 'bool') return node.v;
      if (node.t === 'str' && (node.v === 'true' || node.v === 'false')) return node.v === 'true';
      throw new Error(`bad input: expecting boolean ; instead got ${describeNode(node)} (field ${f.desc.name})`);
    case T.STRING:
      if (node.t === 'null') return '';
      if (node.t !== 'str') throw new Error(`bad input: expecting string ; instead got ${describeNode(node)} (field ${f.desc.name})`);
      return node.v;
    case T.BYTES:
      if (node.t === 'null') return Buffer.alloc(0);
      if (node.t !== 'str') throw new Error(`bad input: expecting string ; instead got ${describeNode(node)} (field ${f.desc.name})`);
      return decodeBase64(f, node.v);
    case T.ENUM: {
      const e = reg.typeOf(f);
      const s = numberText(f, node);
      if (/^[+-]?[0-9]+$/.test(s)) return parseInteger(f, { t: 'str', v: s }, T.INT32);
      if (!e.byName.has(s)) throw new Error(`enum ${JSON.stringify(e.full)} does not have value named ${JSON.stringify(s)}`);
      return e.byName.get(s);
    }
    default: return parseInteger(f, node, t);
  }
}

const isZero = (t, v) => {
  if (t === T.MESSAGE) return false;
  if (v instanceof Long) return v.isZero();
  if (Buffer.isBuffer(v)) return v.length === 0;
  return v === 0 ? !Object.is(v, -0) : v === '' || v === false;
};

function writeValue(w, f, t, v) {
  if (t === T.MESSAGE) w.uint32((f.desc.number << 3) | 2).bytes(v);
  else w.uint32(((f.desc.number << 3) | WIRE(t)) >>> 0)[WRITE[t]](v);
}

// Encodes a JSON object (or null: an empty message) as message `msg`, returning the wire bytes.
function messageFromJson(reg, msg, node, opts) {
  checkWkt(msg);
  if (node.t === 'null') return new Uint8Array(0);
  if (node.t !== 'obj') throw new Error(`bad input: expecting start of JSON object: '{' ; instead got ${describeNode(node)}`);
  const values = new Map(); // field number -> value | [values] | Map(key text -> [keyValue, value])
  for (const [key, v] of node.entries) {
    const f = msg.byName.get(key) || msg.fields.find((g) => g.jsonName === key);
    if (!f) {
      if (opts.allowUnknown) continue;
      throw new Error(`message type ${msg.full} has no known field named ${key}`);
    }
    const num = f.desc.number;
    const oneof = oneofOf(f);
    if (v.t === 'null' || (v.t === 'arr' && v.items.length === 0 && !isRepeated(f))) {
      if (oneof === undefined) { values.delete(num); continue; }
      if (typeNum(f) !== T.MESSAGE) throw new Error(`message type ${msg.full} cannot set field ${key} to null: it is not a message type`);
    }
    if (oneof !== undefined) for (const g of msg.fields) if (g !== f && oneofOf(g) === oneof) values.delete(g.desc.number);
    if (isMapField(reg, f)) {
      if (v.t !== 'obj') throw new Error(`bad input: expecting start of JSON object: '{' ; instead got ${describeNode(v)} (field ${key})`);
      const entry = reg.typeOf(f);
      const kf = entry.byNumber.get(1);
      const vf = entry.byNumber.get(2);
      const m = values.get(num) || new Map();
      for (const [mk, mv] of v.entries) {
        // Keys are JSON strings; numbers and booleans are read from them.
        m.set(mk, [elementFromJson(reg, kf, { t: 'str', v: mk }, opts), elementFromJson(reg, vf, mv, opts)]);
      }
      values.set(num, m);
    } else if (isRepeated(f)) {
      // A bare value is taken as a one-element list; lists given twice are concatenated.
      const items = v.t === 'arr' ? v.items : [v];
      const list = values.get(num) || [];
      for (const item of items) list.push(elementFromJson(reg, f, item, opts));
      values.set(num, list);
    } else {
      // A list given for a singular field: its last element counts.
      values.set(num, elementFromJson(reg, f, v.t === 'arr' ? v.items[v.items.length - 1] : v, opts));
    }
  }
  const w = protobuf.Writer.create();
  for (const f of [...msg.fields].sort(byNumber)) {
    if (!values.has(f.desc.number)) continue;
    const v = values.get(f.desc.number);
    const t = typeNum(f);
    if (isMapField(reg, f)) {
      const entry = reg.typeOf(f);
      for (const [kv, vv] of v.values()) {
        const ew = protobuf.Writer.create();
        writeValue(ew, entry.byNumber.get(1), typeNum(entry.byNumber.get(1)), kv);
        writeValue(ew, entry.byNumber.get(2), typeNum(entry.byNumber.get(2)), vv);
        w.uint32((f.desc.number << 3) | 2).bytes(ew.finish());
      }
    } else if (isRepeated(f)) {
      if (v.length && WIRE(t) !== 2) { // packed, as Go and C++ write proto3 numbers
        w.uint32((f.desc.number << 3) | 2).fork();
        for (const x of v) w[WRITE[t]](x);
        w.ldelim();
      } else for (const x of v) writeValue(w, f, t, x);
    } else if (oneofOf(f) !== undefined || t === T.MESSAGE || f.file.syntax !== 'proto3' || !isZero(t, v)) {
      writeValue(w, f, t, v); // (a proto3 scalar holding its zero value is not written, as in Go)
    }
  }
  return w.finish();
}

// Protobuf wire format -> Map(field number -> value | [values] | Map(key -> value)).
function decodeMessage(reg, msg, buf) {
  checkWkt(msg);
  const r = protobuf.Reader.create(buf);
  const out = new Map();
  while (r.pos < r.len) {
    const tag = r.uint32();
    const num = tag >>> 3;
    const wt = tag & 7;
    const f = msg.byNumber.get(num);
    if (!f) { r.skipType(wt); continue; }
    const t = typeNum(f);
    if (t === T.GROUP) throw failure(`groups (field ${f.full}) are not supported by this grpcurl stand-in`);
    if (isMapField(reg, f)) {
      const entry = reg.typeOf(f);
      const e = decodeMessage(reg, entry, r.bytes());
      const kt = typeNum(entry.byNumber.get(1));
      const vt = typeNum(entry.byNumber.get(2));
      if (!out.has(num)) out.set(num, new Map());
      const k = e.has(1) ? e.get(1) : defaultValue(kt);
      const v = e.has(2) ? e.get(2) : vt === T.MESSAGE ? new Map() : defaultValue(vt);
      out.get(num).set(String(k), [k, v]);
    } else if (t === T.MESSAGE) {
      const v = decodeMessage(reg, reg.typeOf(f), r.bytes());
      if (isRepeated(f)) { if (!out.has(num)) out.set(num, []); out.get(num).push(v); }
      else if (out.has(num)) for (const [k, x] of v) out.get(num).set(k, x); // (a shallow merge)
      else out.set(num, v);
    } else if (isRepeated(f)) {
      if (!out.has(num)) out.set(num, []);
      const arr = out.get(num);
      if (wt === 2 && WIRE(t) !== 2) {
        const end = r.uint32() + r.pos;
        while (r.pos < end) arr.push(r[WRITE[t]]());
      } else arr.push(r[WRITE[t]]());
    } else out.set(num, r[WRITE[t]]());
  }
  return out;
}

// Go's encoding/json string escaping (HTML-safe, as json.Marshal writes it).
function goQuote(s) {
  let out = '"';
  for (const ch of s) {
    const c = ch.codePointAt(0);
    if (ch === '"') out += '\\"';
    else if (ch === '\\') out += '\\\\';
    else if (ch === '\n') out += '\\n';
    else if (ch === '\r') out += '\\r';
    else if (ch === '\t') out += '\\t';
    else if (ch === '\b') out += '\\b';
    else if (ch === '\f') out += '\\f';
    else if (c < 0x20 || ch === '<' || ch === '>' || ch === '&' || c === 0x2028 || c === 0x2029) {
      out += '\\u' + c.toString(16).padStart(4, '0');
    } else if (c >= 0xd800 && c <= 0xdfff) out += '\\ufffd';
    else out += ch;
  }
  return out + '"';
}

// strconv.FormatFloat(v, 'g', -1, bits): the fewest digits that read back as the same float32 or
// float64; exponent form (two-digit exponent at least) when the exponent is < -4 or >= 6.
function formatFloat(t, v) {
  if (Number.isNaN(v)) return '"NaN"';
  if (v === Infinity) return '"Infinity"';
  if (v === -Infinity) return '"-Infinity"';
  if (v === 0) return Object.is(v, -0) ? '-0' : '0';
  let sci = v.toExponential();
  if (t === T.FLOAT) {
    for (let p = 1; p <= 9; p++) {
      const n = Number(v.toPrecision(p));
      if (Math.fround(n) === v) { sci = n.toExponential(); break; }
    }
  }
  const m = /^(-?)([0-9])(?:\.([0-9]+))?e([+-][0-9]+)$/.exec(sci);
  const sign = m[1];
  const digits = m[2] + (m[3] || '');
  const exp = Number(m[4]);
  if (exp < -4 || exp >= 6) {
    const e = Math.abs(exp);
    return `${sign}${digits[0]}${digits.length > 1 ? '.' + digits.slice(1) : ''}e${exp < 0 ? '-' : '+'}${e < 10 ? '0' : ''}${e}`;
  }
  if (exp < 0) return `${sign}0.${'0'.repeat(-exp - 1)}${digits}`;
  const whole = digits.slice(0, exp + 1).padEnd(exp + 1, '0');
  const frac = digits.slice(exp + 1);
  return `${sign}${whole}${frac ? '.' + frac : ''}`;
}

function elementToJson(reg, f, t, v, opts) {
  switch (t) {
    case T.DOUBLE: case T.FLOAT: return { raw: formatFloat(t, v) };
    case T.BOOL: return { raw: v ? 'true' : 'false' };
    case T.STRING: return { raw: goQuote(v) };
    case T.BYTES: return { raw: `"${Buffer.from(v).toString('base64')}"` };
    case T.ENUM: {
      const e = reg.typeOf(f);
      return { raw: e.byNumber.has(v) ? goQuote(e.byNumber.get(v)) : String(v) };
    }
    case T.MESSAGE: return messageToJson(reg, reg.typeOf(f), v, opts);
    default: return { raw: IS_64.has(t) ? `"${v.toString()}"` : String(v) };
  }
}

// Orders map keys as Go does: numbers by value, false before true, strings bytewise.
function compareKeys(t, a, b) {
  if (t === T.STRING) return Buffer.compare(Buffer.from(a), Buffer.from(b));
  if (t === T.BOOL) return Number(a) - Number(b);
  const x = BigInt(a.toString());
  const y = BigInt(b.toString());
  return x < y ? -1 : x > y ? 1 : 0;
}

// The name an answer prints a field under (opts.jsonNames, see the header).
const printedName = (f, opts) => (opts.jsonNames === 'proto' ? f.desc.jsonName || f.desc.name : f.jsonName);

// Builds a tree of { obj: [[key, node]] } | { arr: [node] } | { raw: text } for one message.
function messageToJson(reg, msg, values, opts) {
  checkWkt(msg);
  const entries = [];
  for (const f of [...msg.fields].sort(byNumber)) {
    const t = typeNum(f);
    const name = printedName(f, opts);
    let v = values.get(f.desc.number);
    if (v === undefined) {
      // Unset: left out, or with -emit-defaults its default (null for a message); a oneof member
      // (proto3 `optional` included) is left out even then.
      if (!opts.emitDefaults || oneofOf(f) !== undefined) continue;
      if (isMapField(reg, f)) v = new Map();
      else if (isRepeated(f)) v = [];
      else if (t === T.MESSAGE) { entries.push([name, { raw: 'null' }]); continue; } else v = defaultValue(t);
    }
    if (isMapField(reg, f)) {
      const entry = reg.typeOf(f);
      const kt = typeNum(entry.byNumber.get(1));
      const vf = entry.byNumber.get(2);
      const pairs = [...v.values()].sort((a, b) => compareKeys(kt, a[0], b[0]));
      entries.push([name, { obj: pairs.map(([k, x]) => [String(k), elementToJson(reg, vf, typeNum(vf), x, opts)]) }]);
    } else if (isRepeated(f)) {
      entries.push([name, { arr: v.map((x) => elementToJson(reg, f, t, x, opts)) }]);
    } else {
      entries.push([name, elementToJson(reg, f, t, v, opts)]);
    }
  }
  return { obj: entries };
}

// Go's json.Indent(prefix "", indent "  "), which grpcurl applies to the compact output.
function render(node, indent = '') {
  if (node.raw !== undefined) return node.raw;
  const inner = indent + '  ';
  if (node.obj) {
    if (node.obj.length === 0) return '{}';
    return `{\n${node.obj.map(([k, v]) => `${inner}${goQuote(k)}: ${render(v, inner)}`).join(',\n')}\n${indent}}`;
  }
  if (node.arr.length === 0) return '[]';
  return `[\n${node.arr.map((v) => inner + render(v, inner)).join(',\n')}\n${indent}]`;
}
// ---------------------------------------------------------------------------------------------
// describe: protoprint-like text (compact, sorted elements, fully-qualified type names).

const SCALAR_NAMES = { [T.DOUBLE]: 'double', [T.FLOAT]: 'float', [T.INT64]: 'int64', [T.UINT64]: 'uint64',
  [T.INT32]: 'int32', [T.FIXED64]: 'fixed64', [T.FIXED32]: 'fixed32', [T.BOOL]: 'bool', [T.STRING]: 'string',
  [T.BYTES]: 'bytes', [T.UINT32]: 'uint32', [T.SFIXED32]: 'sfixed32', [T.SFIXED64]: 'sfixed64',
  [T.SINT32]: 'sint32', [T.SINT64]: 'sint64' };

// Names of enum-valued options, from protobufjs's copy of descriptor.proto.
const descriptorProto = require('protobufjs/ext/descriptor');
const optionEnum = (path) => (v) => {
  const e = descriptorProto.lookupEnum(path);
  return typeof v === 'string' ? v : e.valuesById[v] !== undefined ? e.valuesById[v] : String(v);
};
const byName = (a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0);

function optionList(opts, known) {
  const out = [];
  if (!opts) return out;
  for (const [key, text] of known) {
    if (Object.prototype.hasOwnProperty.call(opts, key)) out.push(text(opts[key]));
  }
  return out;
}

function fieldTypeText(reg, f) {
  const t = typeNum(f);
  if (t === T.MESSAGE || t === T.ENUM || t === T.GROUP) return '.' + reg.typeOf(f).full;
  return SCALAR_NAMES[t];
}

function fieldLine(reg, f, inOneof) {
  const d = f.desc;
  let label = '';
  if (isMapField(reg, f)) {
    const entry = reg.typeOf(f);
    return `map<${fieldTypeText(reg, entry.byNumber.get(1))}, ${fieldTypeText(reg, entry.byNumber.get(2))}> ${d.name} = ${d.number}${fieldOptions(f)};`;
  }
  if (isRepeated(f)) label = 'repeated ';
  else if (d.proto3Optional) label = 'optional ';
  else if (!inOneof && f.file.syntax !== 'proto3' && f.file.syntax !== 'editions') {
    label = d.label === 2 || d.label === 'LABEL_REQUIRED' ? 'required ' : 'optional ';
  }
  return `${label}${fieldTypeText(reg, f)} ${d.name} = ${d.number}${fieldOptions(f)};`;
}

function fieldOptions(f) {
  const d = f.desc;
  const opts = optionList(d.options, [
    ['ctype', (v) => `ctype = ${optionEnum('FieldOptions.CType')(v)}`],
    ['deprecated', (v) => `deprecated = ${v}`],
    ['jstype', (v) => `jstype = ${optionEnum('FieldOptions.JSType')(v)}`],
    ['lazy', (v) => `lazy = ${v}`],
    ['packed', (v) => `packed = ${v}`],
  ]);
  if (Object.prototype.hasOwnProperty.call(d, 'defaultValue') && d.defaultValue !== '') {
    opts.unshift(`default = ${typeNum(f) === T.STRING ? JSON.stringify(d.defaultValue) : d.defaultValue}`);
  }
  if (d.jsonName && d.jsonName !== jsonCamelCase(d.name)) opts.push(`json_name = ${JSON.stringify(d.jsonName)}`);
  return opts.length ? ` [${opts.join(', ')}]` : '';
}

function enumText(e, indent) {
  const lines = [`${indent}enum ${e.desc.name} {`];
  for (const o of optionList(e.desc.options, [['allowAlias', (v) => `allow_alias = ${v}`], ['deprecated', (v) => `deprecated = ${v}`]])) {
    lines.push(`${indent}  option ${o};`);
  }
  const values = [...(e.desc.value || [])].sort((a, b) => a.number - b.number || (a.name < b.name ? -1 : 1));
  for (const v of values) lines.push(`${indent}  ${v.name} = ${v.number};`);
  lines.push(`${indent}}`);
  return lines.join('\n');
}

function reservedLines(d, indent) {
  const lines = [];
  const ranges = (d.reservedRange || []).map((r) => (r.end - 1 === r.start ? `${r.start}` : `${r.start} to ${r.end - 1 === 536870911 ? 'max' : r.end - 1}`));
  if (ranges.length) lines.push(`${indent}reserved ${ranges.join(', ')};`);
  if ((d.reservedName || []).length) lines.push(`${indent}reserved ${d.reservedName.map((n) => JSON.stringify(n)).join(', ')};`);
  return lines;
}

function messageText(reg, msg, indent) {
  const d = msg.desc;
  const lines = [`${indent}message ${d.name} {`];
  const inner = indent + '  ';
  for (const o of optionList(d.options, [['deprecated', (v) => `deprecated = ${v}`], ['messageSetWireFormat', (v) => `message_set_wire_format = ${v}`]])) {
    lines.push(`${inner}option ${o};`);
  }
  // Fields and oneofs by number; a oneof sits where its lowest-numbered field would.
  const oneofs = d.oneofDecl || [];
  const items = [];
  const seen = new Set();
  for (const f of msg.fields) {
    const idx = oneofOf(f);
    if (idx === undefined || f.desc.proto3Optional) { items.push({ num: f.desc.number, text: inner + fieldLine(reg, f, false) }); continue; }
    if (seen.has(idx)) continue;
    seen.add(idx);
    const members = msg.fields.filter((g) => oneofOf(g) === idx)
      .sort((a, b) => a.desc.number - b.desc.number);
    const text = [`${inner}oneof ${oneofs[idx].name} {`, ...members.map((g) => `${inner}  ${fieldLine(reg, g, true)}`), `${inner}}`].join('\n');
    items.push({ num: members[0].desc.number, text });
  }
  items.sort((a, b) => a.num - b.num);
  for (const it of items) lines.push(it.text);
  const nested = (d.nestedType || []).filter((n) => !(n.options && n.options.mapEntry)).sort(byName);
  for (const n of nested) lines.push(messageText(reg, reg.get(`${msg.full}.${n.name}`), inner));
  for (const e of [...(d.enumType || [])].sort(byName)) lines.push(enumText(reg.get(`${msg.full}.${e.name}`), inner));
  for (const r of d.extensionRange || []) lines.push(`${inner}extensions ${r.start} to ${r.end - 1 === 536870911 ? 'max' : r.end - 1};`);
  lines.push(...reservedLines(d, inner));
  lines.push(`${indent}}`);
  return lines.join('\n');
}

function methodText(m, indent) {
  const d = m.desc;
  const stream = (b) => (b ? 'stream ' : '');
  const head = `${indent}rpc ${d.name} ( ${stream(d.clientStreaming)}${d.inputType} ) returns ( ${stream(d.serverStreaming)}${d.outputType} )`;
  const opts = optionList(d.options, [
    ['deprecated', (v) => `deprecated = ${v}`],
    ['idempotencyLevel', (v) => `idempotency_level = ${optionEnum('MethodOptions.IdempotencyLevel')(v)}`],
  ]);
  if (!opts.length) return `${head};`;
  return [`${head} {`, ...opts.map((o) => `${indent}  option ${o};`), `${indent}}`].join('\n');
}

function serviceText(s) {
  const lines = [`service ${s.desc.name} {`];
  for (const o of optionList(s.desc.options, [['deprecated', (v) => `deprecated = ${v}`]])) lines.push(`  option ${o};`);
  for (const m of [...s.methods.values()].sort((a, b) => byName(a.desc, b.desc))) lines.push(methodText(m, '  '));
  lines.push('}');
  return lines.join('\n');
}

function describeText(reg, sym) {
  switch (sym.kind) {
    case 'service': return ['a service', serviceText(sym)];
    case 'method': return ['a method', methodText(sym, '')];
    case 'message': return ['a message', messageText(reg, sym, '')];
    case 'enum': return ['an enum', enumText(sym, '')];
    case 'enum value': return ['an enum value', `${sym.desc.name} = ${sym.desc.number};`];
    case 'field': return ['a field', fieldLine(reg, sym, false)];
    default: throw failure(`cannot describe ${sym.full}`);
  }
}

// ---------------------------------------------------------------------------------------------
// The verbs.

async function readAll(stream) {
  const chunks = [];
  for await (const c of stream) chunks.push(c);
  return Buffer.concat(chunks).toString('utf8');
}

async function list(session, symbol) {
  let services;
  try {
    services = await session.listServices();
  } catch (err) {
    throw failure(`Failed to list services: ${rpcErrorText(err)}`);
  }
  services = [...services].sort();
  if (!symbol) {
    if (!services.length) return 'No services\n';
    return services.map((s) => `${s}\n`).join('');
  }
  const sym = await session.findSymbol(symbol).catch((err) => {
    throw failure(`Failed to list methods for service "${symbol}": ${rpcErrorText(err)}`);
  });
  if (!sym || sym.kind !== 'service') {
    throw failure(`Failed to list methods for service "${symbol}": ${sym ? `Symbol "${symbol}" is not a service` : `Service not found: ${symbol}`}`);
  }
  const methods = [...sym.methods.keys()].map((m) => `${sym.full}.${m}`).sort();
  if (!methods.length) return '(No methods)\n';
  return methods.map((m) => `${m}\n`).join('');
}

async function describe(session, symbol) {
  let symbols = symbol ? [symbol] : null;
  if (!symbols) {
    try {
      symbols = [...(await session.listServices())].sort();
    } catch (err) {
      throw failure(`Failed to list services: ${rpcErrorText(err)}`);
    }
    if (!symbols.length) return 'Server returned an empty list of exposed services\n';
  }
  let out = '';
  for (const s of symbols) {
    const sym = await session.findSymbol(s).catch((err) => {
      throw failure(`Failed to resolve symbol "${s}": ${rpcErrorText(err)}`);
    });
    if (!sym) throw failure(`Failed to resolve symbol "${s}": Symbol not found: ${s.replace(/^\./, '')}`);
    const [what, text] = describeText(session.registry, sym);
    out += `${sym.full} is ${what}:\n${text}\n`;
  }
  return out;
}

async function invoke(session, symbol, opts) {
  const fail = (msg) => failure(`Error invoking method "${symbol}": ${msg}`);
  // grpcurl accepts "pkg.Service/Method" and "pkg.Service.Method".
  const cut = symbol.lastIndexOf('/') >= 0 ? symbol.lastIndexOf('/') : symbol.lastIndexOf('.');
  if (cut <= 0) throw fail(`given method name "${symbol}" is not in expected format: 'service/method' or 'service.method'`);
  const svcName = symbol.slice(0, cut).replace(/^\./, '');
  const mName = symbol.slice(cut + 1);
  let svc;
  try {
    svc = (await session.loadSymbol(svcName)) ? session.registry.get(svcName) : null;
  } catch (err) {
    throw fail(`failed to query for service descriptor "${svcName}": ${rpcErrorText(err)}`);
  }
  if (!svc || svc.kind !== 'service') throw fail(`target server does not expose service "${svcName}"`);
  const method = svc.methods.get(mName);
  if (!method) throw fail(`service "${svcName}" does not include a method named "${mName}"`);
  if (method.desc.clientStreaming || method.desc.serverStreaming) {
    throw fail('streaming methods are not supported by this grpcurl stand-in');
  }
  const reg = session.registry;
  const reqType = reg.get(method.desc.inputType);
  const resType = reg.get(method.desc.outputType);

  let text = '';
  if (opts.data === '@') text = await readAll(process.stdin);
  else if (opts.data !== undefined) text = opts.data;
  let request;
  try {
    const messages = parseJsonStream(text);
    if (messages.length > 1) throw new Error(`method "${svc.full}/${mName}" is a unary RPC, but request data contained more than 1 message`);
    request = Buffer.from(messageFromJson(reg, reqType, messages.length ? messages[0] : { t: 'obj', entries: [] }, opts));
  } catch (err) {
    if (err instanceof Exit) throw err;
    throw fail(`error getting request data: ${err.message}`);
  }

  let response;
  try {
    response = await session.unary(`/${svc.full}/${mName}`, request);
  } catch (err) {
    if (err.code === undefined) throw err;
    let msg = 'ERROR:\n';
    msg += `  Code: ${codeName(err.code)}\n`;
    msg += `  Message: ${err.code === grpc.status.DEADLINE_EXCEEDED && /Deadline exceeded/i.test(err.details) ? 'context deadline exceeded' : err.details}\n`;
    throw new Exit(64 + err.code, msg.replace(/\n$/, ''));
  }
  return `${render(messageToJson(reg, resType, decodeMessage(reg, resType, response), opts))}\n`;
}

async function main(argv) {
  const opts = parseArgs(argv);
  const session = new Session(opts);
  try {
    await session.dial();
    if (opts.verb === 'list') return await list(session, opts.symbol);
    if (opts.verb === 'describe') return await describe(session, opts.symbol);
    return await invoke(session, opts.symbol, opts);
  } finally {
    session.close();
  }
}

if (require.main !== module) {
  // For tests of the JSON mapping only.
  module.exports = { Registry, parseJsonStream, messageFromJson, decodeMessage, messageToJson, render, formatFloat, goQuote };
} else main(process.argv.slice(2)).then(
  (out) => {
    process.stdout.write(out);
    process.exit(0);
  },
  (err) => {
    if (err instanceof Exit) {
      if (err.text) (err.exitCode === 0 ? process.stdout : process.stderr).write(`${err.text}\n`);
      process.exit(err.exitCode);
    }
    process.stderr.write(`${PROG} stand-in: ${err && err.stack ? err.stack : err}\n`);
    process.exit(1);
  },
);
