//! The chunked reader gives exactly what a whole read gives, whatever the chunk sizes.

use proptest::prelude::*;
use railrough_io::{
    read_recording_from_reader, Chunk, Fault, IoError, ReadOptions, Recording, RecordingReader,
};

/// 3000 rows at 1 kHz with a speed column, holding one fault of every kind: NaN run,
/// clipped run, dropout, stop and a reversal (negative speed).
fn faulty_recording() -> String {
    let mut s = String::from("time_s,note,speed_mps,accel_mps2\n");
    let mut k = 0usize;
    for i in 0..3000usize {
        if i == 1700 {
            k += 4; // dropout: 4 samples missing
        }
        let t = k as f64 * 1e-3;
        let v = match i {
            800..=1100 => 0.0,
            2200..=2300 => -5.0,
            _ => 15.0 + 5.0 * (i as f64 * 1e-3).sin(),
        };
        let a = match i {
            300..=310 => f64::NAN,
            500..=530 => 49.0,
            _ => (i as f64 * 0.37).sin() * 3.0 + 1e-4 * i as f64,
        };
        s.push_str(&format!("{t},x{i},{v},{a}\n"));
        k += 1;
    }
    s
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Reads in chunks of the given sizes (cycled), checking the chunk invariants on the way.
fn read_chunked(text: &str, sizes: &[usize]) -> (Recording, Vec<Chunk>) {
    let mut reader = RecordingReader::new(text.as_bytes(), &ReadOptions::default()).unwrap();
    let mut rec = Recording {
        time_s: vec![],
        accel_mps2: vec![],
        position_m: vec![],
        sample_rate_hz: reader.sample_rate_hz(),
        position_source: reader.position_source(),
        speed_mps: reader.has_speed_column().then(Vec::new),
        faults: vec![],
        channel_labels: reader.channel_labels().to_vec(),
        extra_channels: vec![],
        extra_faults: vec![],
    };
    let mut chunks = Vec::new();
    let mut settled = 0;
    let mut k = 0;
    while let Some(chunk) = reader.next_chunk(sizes[k % sizes.len()]).unwrap() {
        let want = sizes[k % sizes.len()].max(1);
        assert!(!chunk.is_empty() && chunk.len() <= want);
        assert_eq!(chunk.first_index, rec.len(), "chunks are consecutive");
        assert!(chunk.settled_end >= settled && chunk.settled_end <= chunk.end_index());
        settled = chunk.settled_end;
        rec.time_s.extend_from_slice(&chunk.time_s);
        rec.accel_mps2.extend_from_slice(&chunk.accel_mps2);
        rec.position_m.extend_from_slice(&chunk.position_m);
        if let (Some(all), Some(part)) = (&mut rec.speed_mps, &chunk.speed_mps) {
            all.extend_from_slice(part);
        }
        rec.faults.extend(chunk.faults.iter().cloned());
        chunks.push(chunk);
        k += 1;
    }
    assert_eq!(settled, rec.len(), "the last chunk settles everything");
    assert!(reader.next_chunk(10).unwrap().is_none(), "stays finished");
    rec.faults
        .sort_by_key(|f| (f.start_index, f.end_index, f.kind));
    (rec, chunks)
}

fn assert_same(a: &Recording, b: &Recording) {
    assert_eq!(bits(&a.time_s), bits(&b.time_s));
    assert_eq!(bits(&a.accel_mps2), bits(&b.accel_mps2));
    assert_eq!(bits(&a.position_m), bits(&b.position_m));
    assert_eq!(
        a.speed_mps.as_deref().map(bits),
        b.speed_mps.as_deref().map(bits)
    );
    assert_eq!(a.sample_rate_hz.to_bits(), b.sample_rate_hz.to_bits());
    assert_eq!(a.position_source, b.position_source);
    assert_eq!(a.faults, b.faults);
}

#[test]
fn faulty_recording_has_every_fault_kind() {
    let whole =
        read_recording_from_reader(faulty_recording().as_bytes(), &ReadOptions::default()).unwrap();
    use railrough_io::FaultKind::*;
    for kind in [Gap, NonFinite, Clipped, Stopped, Reversing] {
        assert!(
            whole.faults.iter().any(|f| f.kind == kind),
            "{kind:?} missing from {:?}",
            whole.faults
        );
    }
}

#[test]
fn chunks_of_1_7_and_1000_rows_equal_the_whole_read() {
    let text = faulty_recording();
    let whole = read_recording_from_reader(text.as_bytes(), &ReadOptions::default()).unwrap();
    for size in [1, 7, 1000] {
        let (streamed, chunks) = read_chunked(&text, &[size]);
        assert_same(&streamed, &whole);
        assert_eq!(chunks.len(), whole.len().div_ceil(size));
    }
}

#[test]
fn every_fault_arrives_before_its_rows_are_settled() {
    let text = faulty_recording();
    for size in [1, 7, 1000] {
        let (_, chunks) = read_chunked(&text, &[size]);
        let mut delivered = 0;
        for (j, chunk) in chunks.iter().enumerate() {
            delivered += chunk.faults.len();
            let all_so_far: Vec<&Fault> = chunks[..=j].iter().flat_map(|c| &c.faults).collect();
            assert_eq!(all_so_far.len(), delivered);
            // No fault delivered later may touch a settled row.
            for later in chunks[j + 1..].iter().flat_map(|c| &c.faults) {
                assert!(
                    later.start_index >= chunk.settled_end,
                    "size {size}: {later:?} starts before settled end {}",
                    chunk.settled_end
                );
            }
        }
    }
}

#[test]
fn an_error_after_a_chunk_comes_with_the_next_call() {
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..2000 {
        if i == 1500 {
            text.push_str("1.5,bad,30\n");
        } else {
            text.push_str(&format!(
                "{},{},{}\n",
                i as f64 * 1e-3,
                i % 13,
                i as f64 * 0.02
            ));
        }
    }
    let mut reader = RecordingReader::new(text.as_bytes(), &ReadOptions::default()).unwrap();
    let chunk = reader.next_chunk(1500).unwrap().unwrap();
    assert_eq!(chunk.len(), 1500, "all good rows are handed out");
    let e = reader.next_chunk(1500).unwrap_err();
    // Row 1500 is on line 1502 (header on line 1).
    assert!(
        matches!(e, IoError::InvalidNumber { line: 1502, .. }),
        "{e:?}"
    );
    assert!(reader.next_chunk(1500).unwrap().is_none());
}

#[test]
fn never_moves_fails_the_last_call() {
    let mut text = String::from("time_s,accel_mps2,speed_mps\n");
    for i in 0..3000 {
        text.push_str(&format!("{},{},0.01\n", i as f64 * 1e-3, i % 7));
    }
    let mut reader = RecordingReader::new(text.as_bytes(), &ReadOptions::default()).unwrap();
    let mut rows = 0;
    let err = loop {
        match reader.next_chunk(1000) {
            Ok(Some(c)) => rows += c.len(),
            Ok(None) => panic!("no error"),
            Err(e) => break e,
        }
    };
    assert_eq!(rows, 2000);
    assert!(matches!(err, IoError::NeverMoves { .. }), "{err:?}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Any sequence of chunk sizes gives the whole read.
    #[test]
    fn any_chunk_sizes_equal_the_whole_read(sizes in proptest::collection::vec(0usize..400, 1..8)) {
        let text = faulty_recording();
        let whole = read_recording_from_reader(text.as_bytes(), &ReadOptions::default()).unwrap();
        let (streamed, _) = read_chunked(&text, &sizes);
        assert_same(&streamed, &whole);
    }
}
