// Reads an ISOXML task data zip with the `isoxml` package (ISO 11783-10, an independent
// reader) and prints what it found as one JSON object, for tests/test_isoxml_e2e.cpp to compare
// with the history. The binary time log is read twice: by the package and by the plain parse
// below, which follows the standard's record layout on its own.
//   node tests/isoxml_reader.js TASKDATA.zip
// The package is found through NODE_PATH (scripts/setup installs it).
'use strict';

const fs = require('fs');
const { ISOXMLManager } = require('isoxml');

const ISO_EPOCH_MS = Date.UTC(1980, 0, 1);

function ref(r) {
    return r ? r.xmlId : null;
}

// The time log's records from the header's slots: an empty (null) slot is in every record.
function plainParse(bin, header) {
    const view = new DataView(bin.buffer, bin.byteOffset, bin.byteLength);
    const ptn = (header.attributes.Position || [])[0];
    const p = ptn ? ptn.attributes : {};
    const dlvs = header.attributes.DataLogValue || [];
    const records = [];
    let at = 0;
    const take = (n, get) => {
        if (at + n > bin.byteLength) throw new Error(`record ${records.length} is cut short at byte ${at}`);
        const v = get(at);
        at += n;
        return v;
    };
    while (at < bin.byteLength) {
        const r = {};
        const ms = take(4, (o) => view.getUint32(o, true));
        const days = take(2, (o) => view.getUint16(o, true));
        r.local_ms = ISO_EPOCH_MS + days * 86400000 + ms;
        if (ptn) {
            if (p.PositionNorth === null) r.north = take(4, (o) => view.getInt32(o, true)) / 1e7;
            if (p.PositionEast === null) r.east = take(4, (o) => view.getInt32(o, true)) / 1e7;
            if (p.PositionUp === null) r.up_mm = take(4, (o) => view.getInt32(o, true));
            if (p.PositionStatus === '') r.status = take(1, (o) => view.getUint8(o));
            if (p.PDOP === null) take(2, (o) => view.getUint16(o, true));
            if (p.HDOP === null) r.hdop = take(2, (o) => view.getUint16(o, true)) / 10;
            if (p.NumberOfSatellites === null) r.satellites = take(1, (o) => view.getUint8(o));
            if (p.GpsUtcTime === null) take(4, (o) => view.getUint32(o, true));
            if (p.GpsUtcDate === null) take(2, (o) => view.getUint16(o, true));
        }
        const n = take(1, (o) => view.getUint8(o));
        r.values = {};
        for (let i = 0; i < n; i++) {
            const index = take(1, (o) => view.getUint8(o));
            const value = take(4, (o) => view.getInt32(o, true));
            if (index >= dlvs.length) throw new Error(`record ${records.length}: value index ${index} not in the header`);
            const d = dlvs[index].attributes;
            r.values[`${d.ProcessDataDDI}_${ref(d.DeviceElementIdRef)}`] = value;
        }
        records.push(r);
    }
    return records;
}

function deviceOf(dvc) {
    const a = dvc.attributes;
    const objects = {};
    for (const d of a.DeviceProcessData || [])
        objects[d.attributes.DeviceProcessDataObjectId] = { kind: 'DPD', ddi: d.attributes.DeviceProcessDataDDI };
    for (const d of a.DeviceProperty || [])
        objects[d.attributes.DevicePropertyObjectId] = {
            kind: 'DPT', ddi: d.attributes.DevicePropertyDDI, value: d.attributes.DevicePropertyValue,
        };
    return {
        designator: a.DeviceDesignator,
        elements: (a.DeviceElement || []).map((det) => {
            const e = det.attributes;
            const out = {
                id: ref(det.isoxmlManager.getReferenceByEntity(det)),
                type: e.DeviceElementType, designator: e.DeviceElementDesignator,
                number: e.DeviceElementNumber, parent: e.ParentObjectId, object: e.DeviceElementObjectId,
                process_data: [], properties: {},
            };
            for (const dor of e.DeviceObjectReference || []) {
                const o = objects[dor.attributes.DeviceObjectId];
                if (!o) continue;
                if (o.kind === 'DPD') out.process_data.push(o.ddi);
                else out.properties[o.ddi] = o.value;
            }
            return out;
        }),
    };
}

async function main() {
    const data = fs.readFileSync(process.argv[2]);
    const m = new ISOXMLManager();
    await m.parseISOXMLFile(new Uint8Array(data.buffer, data.byteOffset, data.byteLength), 'application/zip');
    const root = m.rootElement.attributes;
    const byRef = (r) => (r ? r.entity : null);
    const task = root.Task[0];
    const t = task.attributes;
    const tim = (t.Time || [])[0];
    const totals = {};
    for (const d of (tim && tim.attributes.DataLogValue) || [])
        totals[`${d.attributes.ProcessDataDDI}_${ref(d.attributes.DeviceElementIdRef)}`] = d.attributes.ProcessDataValue;
    const pfd = byRef(t.PartfieldIdRef);
    const crop = pfd && byRef(pfd.attributes.CropTypeIdRef);
    const worker = byRef(t.ResponsibleWorkerIdRef);
    const out = {
        warnings: m.getWarnings(),
        version: [root.VersionMajor, root.VersionMinor],
        software: root.ManagementSoftwareManufacturer,
        task: {
            designator: t.TaskDesignator, status: t.TaskStatus,
            field: pfd ? pfd.attributes.PartfieldDesignator : null,
            field_area_m2: pfd ? pfd.attributes.PartfieldArea : null,
            crop: crop ? crop.attributes.CropTypeDesignator : null,
            worker: worker ? worker.attributes.WorkerLastName : null,
            start_ms: tim ? tim.attributes.Start.getTime() : null,
            stop_ms: tim && tim.attributes.Stop ? tim.attributes.Stop.getTime() : null,
            time_type: tim ? tim.attributes.Type : null,
            totals,
        },
        products: (t.ProductAllocation || []).map((pan) => ({
            designator: byRef(pan.attributes.ProductIdRef).attributes.ProductDesignator,
            ddi: pan.attributes.QuantityDDI || null, value: pan.attributes.QuantityValue,
            element: ref(pan.attributes.DeviceElementIdRef),
        })),
        comments: (t.CommentAllocation || []).map((c) => c.attributes.FreeCommentText ?? null),
        device: deviceOf(root.Device[0]),
        timelogs: [],
    };
    for (const tlg of t.TimeLog || []) {
        const parsed = tlg.parseBinaryFile();
        out.timelogs.push({
            name: tlg.attributes.Filename,
            length: tlg.attributes.Filelength,
            bin_bytes: tlg.binaryData ? tlg.binaryData.length : 0,
            parsing_errors: tlg.parsingErrors,
            values_info: parsed.valuesInfo.map((v) => ({ key: v.valueKey, ddi: v.DDINumber ?? null, unit: v.unit ?? null })),
            // The package reads the record's time as if it were UTC: the time zone is the
            // reader's to apply (the standard's time is local).
            records: parsed.timeLogs.map((r) => ({
                local_ms: r.time.getTime(),
                north: r.position ? r.position.PositionNorth : null,
                east: r.position ? r.position.PositionEast : null,
                up_mm: r.position ? r.position.PositionUp : null,
                status: r.position ? r.position.PositionStatus : null,
                hdop: r.position ? r.position.HDOP : null,
                satellites: r.position ? r.position.NumberOfSatellites : null,
                valid_position: r.isValidPosition,
                values: r.values,
            })),
            plain: plainParse(tlg.binaryData, tlg.timeLogHeader),
        });
    }
    process.stdout.write(JSON.stringify(out) + '\n');
}

main().catch((e) => {
    process.stderr.write(`isoxml_reader: ${e.stack || e}\n`);
    process.exit(1);
});
