//! Fragments as rosbridge_suite cuts them: `capabilities/fragmentation.py`,
//! `_fragment_generator` (pieces `msg[i:i+size]` of the serialised message, `num` from 0,
//! `total = ((len(msg)-1) / size) + 1`) and `_create_fragment`
//! (`{"op": "fragment", "id": mid, "data": piece, "num": n, "total": total}`, `mid` an
//! integer from `fragmentation_seed`).

use proptest::prelude::*;
use serde_json::json;

use super::*;
use crate::rosbridge::protocol::{parse_incoming, Incoming};

/// The pieces rosbridge sends for `text` at `size` bytes a piece (ASCII text: the Python
/// slices are of characters).
fn cut(text: &str, size: usize, mid: u64) -> Vec<Fragment> {
    let total = ((text.len() - 1) / size + 1) as u64;
    text.as_bytes()
        .chunks(size)
        .enumerate()
        .map(|(n, piece)| Fragment {
            id: mid.to_string(),
            data: String::from_utf8(piece.to_vec()).unwrap(),
            num: n as u64,
            total,
        })
        .collect()
}

/// A 1,081-beam scan (an LMS1xx at 0.25°) published by rosbridge.
fn scan_text() -> String {
    let ranges: Vec<f64> = (0..1081).map(|i| 1.0 + f64::from(i) / 1000.0).collect();
    json!({"op": "publish", "topic": "/scan", "msg": {"ranges": ranges}}).to_string()
}

#[test]
fn a_scan_cut_by_max_message_size_is_reassembled_in_any_order() {
    let text = scan_text();
    let mut pieces = cut(&text, 1000, 7);
    assert!(pieces.len() > 5);
    pieces.reverse();
    let mut r = Reassembler::default();
    let last = pieces.pop().unwrap();
    for p in pieces {
        assert_eq!(r.push(p, 0.0), Ok(None));
    }
    assert!(r.pending_bytes() > 0);
    assert_eq!(r.push(last, 0.1), Ok(Some(text.clone())));
    assert_eq!(
        (r.pending_messages(), r.pending_bytes(), r.dropped),
        (0, 0, 0)
    );
    assert!(matches!(
        parse_incoming(&text),
        Ok(Incoming::Publish { .. })
    ));
}

#[test]
fn interleaved_messages_and_repeated_pieces_are_kept_apart() {
    let (a, b) = (
        scan_text(),
        json!({"op": "publish", "topic": "/tf", "msg": {}}).to_string(),
    );
    let (pa, pb) = (cut(&a, 700, 1), cut(&b, 10, 2));
    let mut r = Reassembler::default();
    let mut done = Vec::new();
    for (x, y) in pa.iter().zip(pb.iter().chain(std::iter::repeat(&pb[0]))) {
        for f in [x, y] {
            if let Ok(Some(t)) = r.push(f.clone(), 0.0) {
                done.push(t);
            }
        }
    }
    assert!(done.contains(&a) && done.contains(&b), "{}", done.len());
    assert_eq!(r.dropped, 0);
}

#[test]
fn pieces_that_lie_about_their_place_are_refused_and_counted() {
    let mut r = Reassembler::default();
    let f = |num, total| Fragment {
        id: "m".into(),
        data: "x".into(),
        num,
        total,
    };
    assert!(matches!(
        r.push(f(3, 3), 0.0),
        Err(FragmentError::BadIndex { .. })
    ));
    assert!(matches!(
        r.push(f(0, 0), 0.0),
        Err(FragmentError::BadTotal { .. })
    ));
    let e = r.push(f(0, u64::MAX), 0.0).unwrap_err();
    assert!(e.to_string().contains("`total`"), "{e}");
    assert_eq!(r.push(f(0, 3), 0.0), Ok(None));
    assert!(matches!(
        r.push(f(1, 4), 0.0),
        Err(FragmentError::TotalChanged { .. })
    ));
    assert_eq!(
        (r.dropped, r.pending_messages(), r.pending_bytes()),
        (4, 0, 0)
    );
}

#[test]
fn a_message_missing_a_piece_times_out_and_frees_its_bytes() {
    let text = scan_text();
    let mut pieces = cut(&text, 1000, 3);
    pieces.pop();
    let mut r = Reassembler::default();
    for p in pieces {
        r.push(p, 0.0).unwrap();
    }
    assert!(r.expire(TIMEOUT_S).is_empty(), "not yet");
    let e = r.expire(TIMEOUT_S + 0.01);
    assert!(
        matches!(&e[..], [FragmentError::TimedOut { missing: 1, .. }]),
        "{e:?}"
    );
    assert_eq!((r.dropped, r.pending_bytes()), (1, 0));
}

#[test]
fn pending_messages_and_bytes_are_bounded() {
    let mut r = Reassembler::default();
    // One piece each of many two-piece messages: the oldest make room for the newest.
    for id in 0..(MAX_PENDING_MESSAGES as u64 + 3) {
        let f = Fragment {
            id: id.to_string(),
            data: "{".into(),
            num: 0,
            total: 2,
        };
        let result = r.push(f, id as f64 * 0.01);
        if id >= MAX_PENDING_MESSAGES as u64 {
            assert!(
                matches!(result, Err(FragmentError::Evicted { .. })),
                "{result:?}"
            );
        }
    }
    assert_eq!(r.pending_messages(), MAX_PENDING_MESSAGES);
    assert_eq!(r.dropped, 3);
    // One message longer than the limit is dropped as it grows, not held.
    let big = "x".repeat(MAX_MESSAGE_BYTES / 2 + 1);
    let f = |num| Fragment {
        id: "big".into(),
        data: big.clone(),
        num,
        total: 3,
    };
    // Its first piece makes room: a ninth message evicts the oldest.
    assert!(matches!(
        r.push(f(0), 0.5),
        Err(FragmentError::Evicted { .. })
    ));
    assert!(matches!(
        r.push(f(1), 0.5),
        Err(FragmentError::TooLong { .. })
    ));
    assert!(r.pending_bytes() < MAX_PENDING_BYTES);
    // Many near-limit messages: the bytes held never pass the bound.
    for id in 0..6 {
        let f = Fragment {
            id: format!("n{id}"),
            data: "y".repeat(MAX_MESSAGE_BYTES - 1000),
            num: 0,
            total: 2,
        };
        let _ = r.push(f, 1.0);
        assert!(r.pending_bytes() <= MAX_PENDING_BYTES);
    }
}

/// Many empty pieces of one message: each costs its slot, so the bounds hold them in check.
#[test]
fn empty_pieces_count_against_the_bounds() {
    let mut r = Reassembler::default();
    let mut refused = false;
    for num in 0..MAX_FRAGMENTS {
        let f = Fragment {
            id: "e".into(),
            data: String::new(),
            num,
            total: MAX_FRAGMENTS,
        };
        if r.push(f, 0.0).is_err() {
            refused = true;
            break;
        }
    }
    assert!(refused || r.pending_bytes() <= MAX_MESSAGE_BYTES);
    assert!(r.pending_bytes() <= MAX_PENDING_BYTES);
}

proptest! {
    #![proptest_config(crate::test_support::fuzz::config())]

    /// Pieces that lie in every way a server could (indices, totals, repeats, interleaving):
    /// no panic, the bounds always hold, and everything pending expires.
    #[test]
    fn fuzz_rosbridge_fragments_stay_bounded(
        pieces in prop::collection::vec(
            (0u8..12, 0u64..6, 0u64..6, "[a-z]{0,40}", 0.0f64..5.0), 0..200),
    ) {
        let mut r = Reassembler::default();
        let mut t = 0.0;
        for (id, num, total, data, dt) in pieces {
            t += dt / 10.0;
            let f = Fragment { id: id.to_string(), data, num, total };
            if let Ok(Some(text)) = r.push(f, t) {
                prop_assert!(text.len() <= MAX_MESSAGE_BYTES);
            }
            prop_assert!(r.pending_messages() <= MAX_PENDING_MESSAGES);
            prop_assert!(r.pending_bytes() <= MAX_PENDING_BYTES);
        }
        r.expire(t + TIMEOUT_S + 1.0);
        prop_assert_eq!((r.pending_messages(), r.pending_bytes()), (0, 0));
    }
}
