#!/usr/bin/env node
// Decode rosbag2 MCAP files with the libraries Foxglove itself uses to open them:
//   @mcap/core            McapIndexedReader (summary, chunk indexes; the stream reader as the
//                         fallback for files without a usable index, and as a cross-check)
//   @foxglove/wasm-zstd / @foxglove/wasm-lz4   chunk decompression (Foxglove's handlers)
//   @foxglove/rosmsg      parse(schemaText, { ros2: true }) for "ros2msg" schemas
//   @foxglove/rosmsg2-serialization   MessageReader(definitions).readMessage(cdr)
// The channel checks follow Foxglove's parseChannel (packages/mcap-support): message encoding
// "cdr", schema encoding "ros2msg", non-empty schema text.
//
// Usage: node read_bag.mjs [--messages | --all-messages] FILE.mcap [FILE.mcap ...]
//   prints one JSON object per file (one line each) on stdout; --messages adds the whole first
//   and last decoded message of every topic, --all-messages every decoded message (small bags). Exit status 0 when every file was read to its end
//   and every message decoded, 1 otherwise (each problem is in the file's "errors" list and on
//   stderr as "read_bag: FILE: problem"), 2 for a usage error.

import { open } from "node:fs/promises";
import { basename } from "node:path";

import { parse as parseRosmsg } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import lz4 from "@foxglove/wasm-lz4";
import zstd from "@foxglove/wasm-zstd";
import { MCAP_MAGIC, McapIndexedReader, McapStreamReader } from "@mcap/core";

const MAX_ERRORS_PER_TOPIC = 10;

const decompressHandlers = {
  zstd: (buffer, decompressedSize) => zstd.decompress(buffer, Number(decompressedSize)),
  lz4: (buffer, decompressedSize) => lz4(buffer, Number(decompressedSize)),
};

// A few fields per message type, as dotted paths into the decoded message.
const SAMPLE_FIELDS = {
  "balance_msgs/msg/BalanceEstimate": ["header.stamp", "sfpe.point", "sfpe.step_needed", "icp.point", "com", "stance"],
  "balance_msgs/msg/FootContacts": ["header.stamp", "feet.0.name", "feet.0.in_contact", "feet.0.cop"],
  "balance_msgs/msg/GaitTargets": ["header.stamp", "state", "reference_estimator", "reference_point"],
  "sensor_msgs/msg/JointState": ["header.stamp", "name", "position"],
  "rosgraph_msgs/msg/Clock": ["clock"],
  "nav_msgs/msg/Odometry": ["header.stamp", "pose.pose.position", "twist.twist.linear"],
  "geometry_msgs/msg/WrenchStamped": ["header.stamp", "wrench.force"],
  "visualization_msgs/msg/MarkerArray": ["markers.length", "markers.0.ns"],
};

/** IReadable over a file; every read gets its own buffer (the reader may keep views). */
function fileReadable(handle) {
  return {
    async size() {
      return BigInt((await handle.stat()).size);
    },
    async read(offset, size) {
      const length = Number(size);
      const buffer = new Uint8Array(length);
      const { bytesRead } = await handle.read(buffer, 0, length, Number(offset));
      if (bytesRead !== length) {
        throw new Error(`read ${bytesRead} of ${length} bytes at offset ${offset}: the file ends early`);
      }
      return buffer;
    },
  };
}

async function endsWithMagic(handle) {
  const { size } = await handle.stat();
  if (size < MCAP_MAGIC.length) {
    return false;
  }
  const tail = new Uint8Array(MCAP_MAGIC.length);
  await handle.read(tail, 0, tail.length, size - tail.length);
  return tail.every((byte, i) => byte === MCAP_MAGIC[i]);
}

/** JSON-safe plain data: typed arrays to lists, BigInt to number (or string beyond 2^53). */
function plain(value) {
  if (typeof value === "bigint") {
    return Number.isSafeInteger(Number(value)) ? Number(value) : value.toString();
  }
  if (ArrayBuffer.isView(value)) {
    return Array.from(value, plain);
  }
  if (Array.isArray(value)) {
    return value.map(plain);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  if (typeof value === "number" && !Number.isFinite(value)) {
    return String(value); // NaN / Infinity are not JSON
  }
  return value;
}

function field(message, path) {
  let current = message;
  for (const part of path.split(".")) {
    if (current == undefined) {
      return undefined;
    }
    current = current[part];
  }
  return plain(current);
}

function samples(schemaName, message) {
  const paths = SAMPLE_FIELDS[schemaName];
  if (paths == undefined) {
    return { fields: Object.keys(message) };
  }
  return Object.fromEntries(paths.map((path) => [path, field(message, path)]));
}

function describe(err) {
  return err instanceof Error ? err.message : String(err);
}

/** Foxglove's parseChannel for ROS 2: a deserializer for the channel, or an Error. */
function parseChannel(channel, schema) {
  if (channel.messageEncoding !== "cdr") {
    throw new Error(`message encoding '${channel.messageEncoding}' is not 'cdr'`);
  }
  if (schema == undefined) {
    throw new Error(`channel has no schema (schema id ${channel.schemaId})`);
  }
  if (schema.encoding !== "ros2msg") {
    throw new Error(`schema encoding '${schema.encoding}' is not 'ros2msg'`);
  }
  if (schema.data.length === 0 && !["std_msgs/Empty", "std_msgs/msg/Empty"].includes(schema.name)) {
    throw new Error(`schema for ${schema.name} is empty`);
  }
  const definitions = parseRosmsg(new TextDecoder().decode(schema.data), { ros2: true });
  return new MessageReader(definitions);
}

/** Decodes messages channel by channel and collects per-topic results and errors. */
class Decoder {
  constructor(withMessages, allMessages = false) {
    this.withMessages = withMessages || allMessages;
    this.allMessages = allMessages;
    this.topics = new Map(); // topic -> summary
    this.readers = new Map(); // channel id -> MessageReader | Error
    this.errors = [];
    this.errorsByTopic = new Map();
  }

  error(topic, text) {
    const n = (this.errorsByTopic.get(topic) ?? 0) + 1;
    this.errorsByTopic.set(topic, n);
    if (n <= MAX_ERRORS_PER_TOPIC) {
      this.errors.push(text);
    } else if (n === MAX_ERRORS_PER_TOPIC + 1) {
      this.errors.push(`${topic}: further errors on this topic are only counted`);
    }
  }

  addChannel(channel, schema) {
    const entry = {
      schema: schema?.name ?? null,
      schema_encoding: schema?.encoding ?? null,
      message_encoding: channel.messageEncoding,
      message_count: 0,
      decode_errors: 0,
      trailing_bytes_messages: 0,
      first_log_time: null,
      last_log_time: null,
    };
    if (!this.topics.has(channel.topic)) {
      this.topics.set(channel.topic, entry);
    }
    try {
      this.readers.set(channel.id, parseChannel(channel, schema));
    } catch (err) {
      this.readers.set(channel.id, err instanceof Error ? err : new Error(String(err)));
      this.error(channel.topic, `${channel.topic}: schema ${schema?.name ?? "?"} rejected: ${describe(err)}`);
    }
  }

  message(channel, record) {
    const entry = this.topics.get(channel.topic);
    const index = entry.message_count;
    entry.message_count += 1;
    const time = plain(record.logTime);
    entry.first_log_time ??= time;
    entry.last_log_time = time;
    const reader = this.readers.get(channel.id);
    if (reader instanceof Error) {
      entry.decode_errors += 1;
      this.error(channel.topic, `${channel.topic}[${index}]: not decoded, its schema was rejected`);
      if (this.allMessages) {
        (entry.messages ??= []).push(null);
      }
      return;
    }
    let decoded;
    try {
      decoded = reader.readMessage(record.data);
    } catch (err) {
      entry.decode_errors += 1;
      this.error(channel.topic, `${channel.topic}[${index}]: decode failed (${record.data.byteLength} bytes): ${describe(err)}`);
      if (this.allMessages) {
        (entry.messages ??= []).push(null);
      }
      return;
    }
    if (reader.lastReadHadTrailingBytes()) {
      entry.trailing_bytes_messages += 1;
      const extra = record.data.byteLength - reader.lastReadByteLength();
      entry.max_trailing_bytes = Math.max(entry.max_trailing_bytes ?? 0, extra);
    }
    if (index === 0) {
      entry.first = samples(entry.schema, decoded);
      if (this.withMessages) {
        entry.first_message = plain(decoded);
      }
    }
    if (this.allMessages) {
      (entry.messages ??= []).push(plain(decoded));
    }
    if (this.withMessages) {
      entry.last_message_index = index;
      entry.last_message = decoded; // made plain at the end
    }
  }

  topicsJson() {
    const out = {};
    for (const [topic, entry] of [...this.topics].sort(([a], [b]) => a.localeCompare(b))) {
      if (entry.last_message !== undefined) {
        entry.last_message = plain(entry.last_message);
      }
      out[topic] = entry;
    }
    return out;
  }
}

/** Foxglove's tryCreateIndexedReader: the indexed reader, or undefined for an unindexed file. */
async function tryIndexedReader(handle) {
  const reader = await McapIndexedReader.Initialize({ readable: fileReadable(handle), decompressHandlers });
  if (reader.chunkIndexes.length === 0 || reader.channelsById.size === 0) {
    return undefined;
  }
  return reader;
}

async function readIndexed(reader, decoder) {
  for (const channel of reader.channelsById.values()) {
    decoder.addChannel(channel, reader.schemasById.get(channel.schemaId));
  }
  for await (const record of reader.readMessages({ validateCrcs: true })) {
    decoder.message(reader.channelsById.get(record.channelId), record);
  }
  const metadata = [];
  for await (const record of reader.readMetadata()) {
    metadata.push(record.name);
  }
  return {
    profile: reader.header.profile,
    library: reader.header.library,
    statistics_message_count: reader.statistics ? plain(reader.statistics.messageCount) : null,
    chunks: reader.chunkIndexes.length,
    compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
    metadata,
  };
}

async function readStream(handle, decoder) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  const channels = new Map();
  const schemas = new Map();
  const metadata = [];
  let header;
  const chunk = new Uint8Array(1 << 20);
  let position = 0;
  for (;;) {
    const { bytesRead } = await handle.read(chunk, 0, chunk.length, position);
    if (bytesRead === 0) {
      break;
    }
    position += bytesRead;
    reader.append(chunk.slice(0, bytesRead));
    for (let record; (record = reader.nextRecord()) !== undefined; ) {
      switch (record.type) {
        case "Header":
          header = record;
          break;
        case "Schema":
          schemas.set(record.id, record);
          break;
        case "Channel":
          if (!channels.has(record.id)) {
            channels.set(record.id, record);
            decoder.addChannel(record, schemas.get(record.schemaId));
          }
          break;
        case "Message":
          if (!channels.has(record.channelId)) {
            throw new Error(`message on unknown channel ${record.channelId}`);
          }
          decoder.message(channels.get(record.channelId), record);
          break;
        case "Metadata":
          metadata.push(record.name);
          break;
        default:
          break;
      }
    }
  }
  if (!reader.done()) {
    throw new Error(
      `the file ends inside a record after ${position} bytes (${reader.bytesRemaining()} unparsed bytes, no footer): truncated or still being written`,
    );
  }
  return { profile: header?.profile, library: header?.library, metadata };
}

async function readFile(path, withMessages, allMessages) {
  const result = { file: path, name: basename(path), reader: null, ok: false, errors: [] };
  let handle;
  try {
    handle = await open(path, "r");
  } catch (err) {
    result.errors.push(`cannot open: ${describe(err)}`);
    return result;
  }
  try {
    let decoder = new Decoder(withMessages, allMessages);
    let indexed;
    result.notes = [];
    try {
      indexed = await tryIndexedReader(handle);
      if (indexed == undefined) {
        result.notes.push("no chunk indexes or channels in the summary (unindexed file): read as a stream");
      }
    } catch (err) {
      // Foxglove logs this and reads the file as a stream. A complete file without a summary
      // is fine that way (a note); a file without its closing magic is an error.
      if (await endsWithMagic(handle)) {
        result.notes.push(`indexed reader: ${describe(err)}: read as a stream`);
      } else {
        result.errors.push(
          `indexed reader: no MCAP magic at the end of the file (truncated, or never closed by its writer); ${describe(err)}`,
        );
      }
    }
    if (indexed != undefined) {
      try {
        Object.assign(result, await readIndexed(indexed, decoder));
        result.reader = "indexed";
      } catch (err) {
        result.errors.push(`indexed reader: ${describe(err)}`);
        indexed = undefined;
        decoder = new Decoder(withMessages, allMessages);
      }
    }
    if (indexed == undefined) {
      result.reader = "stream";
      try {
        Object.assign(result, await readStream(handle, decoder));
      } catch (err) {
        result.errors.push(`stream reader: ${describe(err)}`);
      }
    }
    // Cross-check: the stream reader must see the same messages per topic as the index.
    if (result.reader === "indexed") {
      const check = new Decoder(false);
      try {
        await readStream(handle, check);
        for (const [topic, entry] of decoder.topics) {
          const streamed = check.topics.get(topic)?.message_count ?? 0;
          if (streamed !== entry.message_count) {
            result.errors.push(`${topic}: ${entry.message_count} messages by the index, ${streamed} in the stream`);
          }
        }
        for (const topic of check.topics.keys()) {
          if (!decoder.topics.has(topic)) {
            result.errors.push(`${topic}: in the stream but not in the summary`);
          }
        }
      } catch (err) {
        result.errors.push(`stream reader: ${describe(err)}`);
      }
    }
    result.message_count = [...decoder.topics.values()].reduce((n, t) => n + t.message_count, 0);
    if (result.statistics_message_count != null && result.statistics_message_count !== result.message_count) {
      result.errors.push(`statistics say ${result.statistics_message_count} messages, ${result.message_count} were read`);
    }
    result.topics = decoder.topicsJson();
    result.errors.push(...decoder.errors);
  } finally {
    await handle.close();
  }
  result.ok = result.errors.length === 0;
  return result;
}

async function main(argv) {
  const withMessages = argv.includes("--messages");
  const allMessages = argv.includes("--all-messages");
  const files = argv.filter((arg) => arg !== "--messages" && arg !== "--all-messages");
  if (files.length === 0 || files.some((f) => f.startsWith("--"))) {
    process.stderr.write("usage: node read_bag.mjs [--messages | --all-messages] FILE.mcap [FILE.mcap ...]\n");
    return 2;
  }
  await zstd.isLoaded;
  await lz4.isLoaded;
  let status = 0;
  for (const path of files) {
    const result = await readFile(path, withMessages, allMessages);
    process.stdout.write(`${JSON.stringify(result)}\n`);
    for (const text of result.errors) {
      process.stderr.write(`read_bag: ${path}: ${text}\n`);
    }
    if (!result.ok) {
      status = 1;
    }
  }
  return status;
}

process.exitCode = await main(process.argv.slice(2));
