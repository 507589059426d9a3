// Read one MCAP log with Foxglove's own library (@mcap/core, zstd from @foxglove/wasm-zstd), twice:
// through the summary index (McapIndexedReader) and as a stream (McapStreamReader, 64 KiB pieces),
// CRCs checked. Prints one JSON object: per reader, the header's library, the metadata records and
// per topic the message count, first/last log_time and the sum of every JSON field.
// Usage: node read_mcap.js LOG.mcap   (tests/test_foxglove_mcap.py runs it)
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const zstd = require("@foxglove/wasm-zstd");

function handlers() {
  return { zstd: (data, size) => zstd.decompress(data, Number(size)) };
}

function summarise(acc, channel, msg) {
  const topic = channel.topic;
  const t = (acc[topic] ??= { count: 0, first: null, last: null, sums: {} });
  t.count += 1;
  const lt = msg.logTime.toString();
  if (t.first === null) t.first = lt;
  t.last = lt;
  const obj = JSON.parse(new TextDecoder().decode(msg.data));
  for (const [k, v] of Object.entries(obj)) t.sums[k] = (t.sums[k] ?? 0) + v;
}

async function indexed(bytes) {
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers: handlers() });
  const topics = {};
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    summarise(topics, reader.channelsById.get(msg.channelId), msg);
  }
  const metadata = {};
  for await (const m of reader.readMetadata()) metadata[m.name] = Object.fromEntries(m.metadata);
  return { library: reader.header.library, metadata, topics, messages: Number(reader.statistics.messageCount) };
}

function streamed(bytes) {
  const reader = new McapStreamReader({ decompressHandlers: handlers(), validateCrcs: true });
  const channels = new Map();
  const topics = {};
  const metadata = {};
  let library = null;
  let messages = 0;
  for (let off = 0; off < bytes.byteLength; off += 65536) {
    reader.append(bytes.subarray(off, Math.min(bytes.byteLength, off + 65536)));
    for (let rec; (rec = reader.nextRecord()); ) {
      if (rec.type === "Header") library = rec.library;
      else if (rec.type === "Channel") channels.set(rec.id, rec);
      else if (rec.type === "Metadata") metadata[rec.name] = Object.fromEntries(rec.metadata);
      else if (rec.type === "Message") {
        messages += 1;
        summarise(topics, channels.get(rec.channelId), rec);
      }
    }
  }
  if (!reader.done()) throw new Error("stream reader did not reach the end of the file");
  return { library, metadata, topics, messages };
}

(async () => {
  await zstd.isLoaded;
  const bytes = new Uint8Array(fs.readFileSync(process.argv[2]));
  const out = { indexed: await indexed(bytes), streamed: streamed(bytes) };
  process.stdout.write(JSON.stringify(out));
})().catch((e) => {
  process.stderr.write(String(e && e.stack ? e.stack : e) + "\n");
  process.exit(1);
});
