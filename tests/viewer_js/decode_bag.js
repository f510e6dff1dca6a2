// Decode a bag's viewer topics with Foxglove's own libraries, as the Foxglove app does:
// @mcap/core reads the MCAP (indexed), @mcap/support decompresses its chunks, @foxglove/rosmsg
// parses each channel's ros2msg schema, @foxglove/rosmsg2-serialization decodes the CDR.
// Prints one JSON report on stdout for the Python test to check: usage `node decode_bag.js BAG`.
'use strict';

const fs = require('node:fs/promises');
const { McapIndexedReader } = require('@mcap/core');
const { loadDecompressHandlers } = require('@mcap/support');
const { parse } = require('@foxglove/rosmsg');
const { MessageReader } = require('@foxglove/rosmsg2-serialization');

const WORLD = 'world';
const TF_SAMPLES = 40; // /tf messages checked against the state of the same stamp

class FileReadable {
  constructor(handle, size) {
    this.handle = handle;
    this.bytes = BigInt(size);
  }
  async size() {
    return this.bytes;
  }
  async read(offset, size) {
    const buffer = new Uint8Array(Number(size));
    await this.handle.read(buffer, 0, Number(size), Number(offset));
    return buffer;
  }
}

function stampNs(stamp) {
  return BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nanosec);
}

function multiply(a, b) {
  return {
    x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
    y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
    z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
  };
}

function rotate(q, v) {
  const p = multiply(multiply(q, { x: v.x, y: v.y, z: v.z, w: 0 }), {
    x: -q.x,
    y: -q.y,
    z: -q.z,
    w: q.w,
  });
  return { x: p.x, y: p.y, z: p.z };
}

// The pose of `frame` in world by walking its parents, as a tf buffer does; null if broken.
function worldPose(parents, frame) {
  const chain = [frame];
  let translation = { x: 0, y: 0, z: 0 };
  let rotation = { x: 0, y: 0, z: 0, w: 1 };
  let current = frame;
  while (current !== WORLD) {
    const edge = parents.get(current);
    if (edge === undefined || chain.length > 64) {
      return { chain, pose: null };
    }
    const moved = rotate(edge.rotation, translation);
    translation = {
      x: edge.translation.x + moved.x,
      y: edge.translation.y + moved.y,
      z: edge.translation.z + moved.z,
    };
    rotation = multiply(edge.rotation, rotation);
    current = edge.parent;
    chain.push(current);
  }
  return { chain, pose: [translation.x, translation.y, translation.z] };
}

async function main() {
  const path = process.argv[2];
  const handle = await fs.open(path, 'r');
  const { size } = await handle.stat();
  const reader = await McapIndexedReader.Initialize({
    readable: new FileReadable(handle, size),
    decompressHandlers: await loadDecompressHandlers(),
  });
  const readers = new Map();
  const report = { profile: reader.header.profile, channels: {}, counts: {} };
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    const text = new TextDecoder().decode(schema.data);
    readers.set(channel.id, new MessageReader(parse(text, { ros2: true })));
    report.channels[channel.topic] = {
      schema: schema.name,
      schemaEncoding: schema.encoding,
      messageEncoding: channel.messageEncoding,
      qos: channel.metadata.get('offered_qos_profiles') ?? null,
    };
  }
  const parents = new Map();
  const feetAt = new Map(); // stamp -> {foot: [x, y, z]} from /quadruped_state
  const tfSamples = [];
  const markers = new Map();
  let tfCount = 0;
  let description = null;
  let cloud = null;
  for await (const message of reader.readMessages()) {
    const channel = reader.channelsById.get(message.channelId);
    const topic = channel.topic;
    report.counts[topic] = (report.counts[topic] ?? 0) + 1;
    const decoded = readers.get(message.channelId).readMessage(message.data);
    if (topic === '/quadruped_state') {
      const feet = {};
      for (const foot of decoded.feet) {
        feet[foot.foot_id] = {
          position: [foot.foot_position.x, foot.foot_position.y, foot.foot_position.z],
          inContact: foot.in_contact,
        };
      }
      feetAt.set(stampNs(decoded.header.stamp), feet);
    } else if (topic === '/tf') {
      for (const t of decoded.transforms) {
        parents.set(t.child_frame_id, {
          parent: t.header.frame_id,
          translation: t.transform.translation,
          rotation: t.transform.rotation,
        });
      }
      tfCount += 1;
      const stamp = stampNs(decoded.transforms[0].header.stamp);
      if (tfCount % 7 === 1 && tfSamples.length < TF_SAMPLES) {
        const frames = {};
        for (const frame of parents.keys()) {
          if (frame.endsWith('_FOOT')) {
            frames[frame] = worldPose(parents, frame);
          }
        }
        tfSamples.push({ stamp, feet: frames });
      }
    } else if (topic === '/footholds') {
      for (const m of decoded.markers) {
        markers.set(m.id, {
          id: m.id,
          ns: m.ns,
          type: m.type,
          frame: m.header.frame_id,
          position: [m.pose.position.x, m.pose.position.y, m.pose.position.z],
          color: [m.color.r, m.color.g, m.color.b, m.color.a],
          diameter: m.scale.x,
        });
      }
    } else if (topic === '/robot_description') {
      description = decoded.data;
    } else if (topic === '/terrain') {
      cloud = {
        frame: decoded.header.frame_id,
        width: decoded.width,
        height: decoded.height,
        fields: decoded.fields.map((f) => f.name),
        pointStep: decoded.point_step,
        bytes: decoded.data.length,
      };
    }
  }
  await handle.close();
  // Matched after reading: a state and the /tf of its stamp share one log time, in any order.
  report.tfSamples = tfSamples.map((s) => ({
    stamp: s.stamp.toString(),
    feet: s.feet,
    state: feetAt.get(s.stamp) ?? null,
  }));
  report.markers = [...markers.values()].sort((a, b) => a.id - b.id);
  report.robotDescription = description;
  report.lastCloud = cloud;
  process.stdout.write(JSON.stringify(report));
}

main().catch((err) => {
  process.stderr.write(`decode_bag.js: ${err.stack ?? err}\n`);
  process.exit(1);
});
